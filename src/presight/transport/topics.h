// The DDS topics of presight: names (ROS 2 style, "rt/" + the ROS topic name), the message type each
// carries and the QoS profile of dds.h both ends use. docs/transport.md has the same table.
#pragma once

namespace presight::transport {

// Operator -> site.
inline constexpr const char* kSetpointTopic = "rt/presight/setpoints";           // SetpointMessage, SetpointQos
inline constexpr const char* kTaskRequestTopic = "rt/presight/task_request";     // TaskRequestMessage, CommandQos
inline constexpr const char* kImageReceiptTopic = "rt/presight/image_receipts";  // ImageReceiptMessage, CommandQos(32)
// Site -> operator.
inline constexpr const char* kTaskStatusTopic = "rt/presight/task_status";  // TaskStatusMessage, CommandQos
inline constexpr const char* kJointStateTopic = "rt/joint_states";          // JointStateMessage, StateQos
inline constexpr const char* kToolPoseTopic = "rt/presight/tool_pose";      // PoseStampedMessage, StateQos
inline constexpr const char* kCameraPoseTopic = "rt/presight/camera_pose";  // PoseStampedMessage (world frame,
                                                                            // stamped as the image), ImageQos
inline constexpr const char* kSiteStatusTopic = "rt/presight/site_status";  // SiteStatusMessage, StateQos
inline constexpr const char* kCameraImageTopic = "rt/camera/image_raw";     // ImageMessage, ImageQos
inline constexpr const char* kCameraCompressedTopic = "rt/camera/image_raw/compressed";  // CompressedImageMessage,
                                                                                         // ImageQos
inline constexpr const char* kCameraInfoTopic = "rt/camera/camera_info";                 // CameraInfoMessage, StateQos
// Evaluation (either side) -> operator.
inline constexpr const char* kAccuracyTopic = "rt/presight/accuracy";  // AccuracyMessage, StateQos
// Model building (site -> operator): measured object poses and texture patches. Defined on the wire
// and in recordings; their producers (the reconstruction from stereo and laser stripes) come later.
inline constexpr const char* kModelUpdateTopic = "rt/presight/model_updates";     // ModelUpdateMessage, CommandQos
inline constexpr const char* kTexturePatchTopic = "rt/presight/texture_patches";  // TexturePatchMessage, ImageQos
// Clock sync: clock_sync.h's kClockPingTopic and kClockPongTopic (ClockSyncMessage, CommandQos).

}  // namespace presight::transport
