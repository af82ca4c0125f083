# A small scene in presight's scene format (docs/scene-format.md): a floor, a pan-tilt camera head,
# a valve handwheel, a door with discrete states, a lamp, the PUMA 560 and a short script.
# Lengths in metres, angles in degrees, colours linear RGB in [0, 1] unless named _srgb.
name: example
description: a floor, a pan-tilt head with a camera and a laser, a valve, a door and the robot

materials:
  - name: floor
    albedo_srgb: [0.8, 0.8, 0.8]       # multiplied by the texture
    texture: {procedural: concrete, seed: 3, size: 256}
    uv_scale: 0.5                       # the texture repeats every 2 m
  - name: steel
    albedo: [0.55, 0.56, 0.58]
    specular: 0.3
    shininess: 40
  - name: sign
    albedo: [1, 1, 1]
    texture: {procedural: signage, seed: 1, size: 256}
  - name: lamp
    albedo: [0.8, 0.8, 0.8]
    emission: [8, 8, 8]                 # W/(m^2 sr)

objects:
  - name: floor
    parts:
      - {name: slab, shape: plane, size: [4, 3], divisions: [4, 3], material: floor}
  - name: sign
    pose: {xyz: [-1.5, 1.0, 1.2], rpy: [90, 0, 90]}    # a plane facing +x, texture upright
    parts:
      - {name: face, shape: plane, size: [0.4, 0.4], material: sign, uv_fit: true}
  - name: head_mount                    # a pure frame: no parts
    pose: {xyz: [1.5, 0, 1.5], rpy: [0, 0, 180]}
  - name: head_pan
    parent: head_mount
    articulation: {type: revolute, variable: head.pan, axis: [0, 0, 1], initial: 0, min: -90, max: 90}
    parts:
      - {name: body, shape: cylinder, radius: 0.05, length: 0.1, material: steel, pose: {xyz: [0, 0, -0.06]}}
  - name: head_tilt
    parent: head_pan
    articulation: {type: revolute, variable: head.tilt, axis: [0, 1, 0], initial: 20, min: -60, max: 60}
  - name: valve
    pose: {xyz: [0, 1.4, 1.0], rpy: [90, 0, 0]}
    articulation: {type: revolute, variable: valve.angle}
    parts:
      - {name: rim, shape: torus_section, bend_radius: 0.1, pipe_radius: 0.01, angle: 360, material: steel}
      - {name: hub, shape: sphere, radius: 0.02, segments: 24, material: steel}
  - name: door
    pose: {xyz: [-1.0, -1.4, 0]}
    articulation:
      type: discrete                    # variable door.state
      states:
        - {name: closed}
        - {name: open, pose: {xyz: [0.8, 0, 0]}}
        - {name: removed, visible: false}
    parts:
      - {name: panel, shape: box, size: [0.8, 0.04, 2.0], material: steel, pose: {xyz: [0, 0, 1]}}
  - name: panel
    known: false                        # not in the operator's model: it must be sensed
    pose: {xyz: [0.5, -1.0, 0.6]}
    parts:
      - name: bowl                      # 0.8 x^2 + 0.5 y^2 - z = 0 (coefficients a..j)
        shape: quadric
        coefficients: [0.8, 0, 0, 0, 0.5, 0, 0, 0, -0.5, 0]
        size: [0.6, 0.4]
        divisions: 16
        material: steel
  - name: lamp
    parts:
      - {name: diffuser, shape: plane, size: [1, 0.3], material: lamp, pose: {xyz: [0, 0, 2.4995], rpy: [180, 0, 0]}}

lights:
  - {name: ceiling, type: area, pose: {xyz: [0, 0, 2.499], rpy: [180, 0, 0]}, size: [1, 0.3], radiance: [8, 8, 8]}
  - {name: spot, type: spot, parent: head_tilt, pose: {xyz: [0.05, 0, 0.1], rpy: [0, 90, 0]},
     intensity: [3, 3, 3], spot_inner: 15, spot_outer: 25, on: false}

cameras:
  - name: left
    parent: head_tilt
    pose: {xyz: [0, 0.06, 0], rpy: [-90, 0, -90]}   # OpenCV axes: z along the head's x, y down
    intrinsics: {fx: 1200, fy: 1200, cx: 319.5, cy: 239.5, width: 640, height: 480}
    distortion: [-0.1, 0.02, 0, 0]      # OpenCV order k1 k2 p1 p2 [k3 [k4 k5 k6]]
    effects: {exposure: 1.0, gamma: 2.2, noise_sigma: 1.0}

lasers:
  - {name: stripe, parent: head_tilt, pose: {xyz: [0, -0.4, 0], rpy: [0, 90, 0]}, fan_angle: 30, line_width: 0.001,
     power: 1.0}

robot:
  pose: {xyz: [-0.5, 0, 0.66]}         # frame 0 (the shoulder) in the world
  initial_q: [0, 45, -180, 0, -45, 0]  # degrees
  pedestal_height: 0.66
  material: steel

script:
  - {time: 1.0, set: head.pan, value: 30}           # degrees for a revolute variable
  - {time: 2.0, light: spot, on: true}
  - {time: 3.0, set: door.state, state: open}
  - {time: 4.0, move: panel, pose: {xyz: [0.8, -1.0, 0.6]}}
