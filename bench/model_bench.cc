// Cost of the world model per display frame: a snapshot of the built-in work cell (every frame
// resolved, meshes shared), the world timeline's state and snapshot at a time with a recorded task
// history, and making the procedural textures of the built-in scenes.
//
//   model_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "presight/model/procedural_texture.h"
#include "presight/model/workcell.h"
#include "presight/model/world_timeline.h"
#include "presight/robot/disassembly.h"
#include "presight/robot/puma560.h"

namespace {

using presight::model::Scene;
using presight::model::WorldTimeline;
using presight::robot::JointVector;
using presight::robot::TaskEvent;
using presight::robot::TaskEventType;

const Scene& Workcell() {
  static const Scene scene = *presight::model::LoadBuiltinScene("workcell");
  return scene;
}

void BM_WorkcellSnapshot(benchmark::State& bench) {
  const Scene& scene = Workcell();
  presight::model::SceneState state = scene.InitialState();
  int i = 0;
  for (auto _ : bench) {
    state.robot_q[0] = 0.001 * (i++ % 100);  // a new arm pose every frame
    auto snapshot = scene.Snapshot(state);
    benchmark::DoNotOptimize(snapshot);
  }
}
BENCHMARK(BM_WorkcellSnapshot)->Unit(benchmark::kMicrosecond);

// One minute of joint states at 100 Hz and a tool change, a grasp and a release every 10 s.
WorldTimeline MakeTimeline(const Scene& scene) {
  WorldTimeline timeline(scene);
  const JointVector home = presight::robot::DisassemblyCellLayout().home;
  for (int k = 0; k <= 6000; ++k) {
    JointVector q = home;
    q[0] += 0.3 * std::sin(0.01 * k);
    q[1] += 0.1 * std::sin(0.013 * k);
    (void)timeline.AddRobotState(0.01 * k, q);
  }
  for (int cycle = 0; cycle < 6; ++cycle) {
    const double t = 10.0 * cycle;
    const std::vector<std::pair<TaskEventType, std::string>> events = {
        {TaskEventType::kToolLocked, "gripper"},   {TaskEventType::kToolPicked, "gripper"},
        {TaskEventType::kObjectGrasped, "bolt_1"}, {TaskEventType::kObjectReleased, "bolt_1"},
        {TaskEventType::kToolReleased, "gripper"}, {TaskEventType::kToolReturned, "gripper"}};
    for (std::size_t e = 0; e < events.size(); ++e) {
      TaskEvent event;
      event.time = presight::SiteTimeFromSeconds(t + 1.0 + e);
      event.type = events[e].first;
      event.object = events[e].second;
      (void)timeline.AddTaskEvent(event);
    }
  }
  return timeline;
}

void BM_TimelineSnapshotAt(benchmark::State& bench) {
  const WorldTimeline timeline = MakeTimeline(Workcell());
  double t = 30.0;
  for (auto _ : bench) {
    t = t >= 59.0 ? 30.0 : t + 1.0 / 90.0;  // display frames
    auto snapshot = timeline.SnapshotAt(t);
    benchmark::DoNotOptimize(snapshot);
  }
}
BENCHMARK(BM_TimelineSnapshotAt)->Unit(benchmark::kMicrosecond);

void BM_ProceduralTexture(benchmark::State& bench) {
  presight::model::ProceduralTextureOptions options;
  options.pattern = static_cast<presight::model::ProceduralPattern>(bench.range(0));
  options.width = 512;
  for (auto _ : bench) {
    auto image = presight::model::MakeProceduralTexture(options);
    benchmark::DoNotOptimize(image);
  }
  bench.SetLabel(std::string(presight::model::ProceduralPatternName(options.pattern)));
}
BENCHMARK(BM_ProceduralTexture)->DenseRange(0, 6)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
