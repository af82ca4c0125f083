# node: the distributed nodes (site, link, operator) over DDS and the replay of a recorded session.
presight_add_library(node
  SRCS session_clock.cc node_messages.cc site_node.cc link_node.cc operator_node.cc replay.cc
  HDRS session_clock.h node_messages.h site_node.h link_node.h operator_node.h replay.h
  DEPS presight::util presight::transport presight::robot presight::eval
  PRIVATE_DEPS presight::sim presight::model presight::image presight::predict presight::render nlohmann_json::nlohmann_json)
