// Conversion between the message structs of messages.h and the C types idlc generates from idl/*.idl.
// Private to the transport library (it includes Cyclone DDS and generated headers).
//
// Wire<M> gives, for a message struct M: Sample (the generated C struct), Descriptor() (its topic
// descriptor), ToWire (fills a Sample that points into the message and a Scratch; valid while both
// live, enough for one dds_write) and FromWire (copies a received Sample into M, or an Error when it
// is malformed, e.g. a sequence whose length and buffer disagree).
#pragma once

#include <dds/dds.h>

#include <deque>
#include <string>
#include <vector>

#include "builtin_interfaces.h"
#include "geometry_msgs.h"
#include "presight/transport/messages.h"
#include "presight/util/status.h"
#include "presight_msgs.h"
#include "sensor_msgs.h"
#include "std_msgs.h"

namespace presight::transport::internal {

// Storage that a Sample being written points into (arrays of string pointers).
struct Scratch {
  std::deque<std::vector<char*>> string_arrays;
};

template <typename Message>
struct Wire;

#define PRESIGHT_TRANSPORT_WIRE(Message, CType)                                     \
  template <>                                                                       \
  struct Wire<Message> {                                                            \
    using Sample = CType;                                                           \
    static const dds_topic_descriptor_t* Descriptor() { return &CType##_desc; }     \
    static Status ToWire(const Message& message, Sample& sample, Scratch& scratch); \
    static Result<Message> FromWire(const Sample& sample);                          \
  };

PRESIGHT_TRANSPORT_WIRE(JointStateMessage, sensor_msgs_msg_dds__JointState_)
PRESIGHT_TRANSPORT_WIRE(ImageMessage, sensor_msgs_msg_dds__Image_)
PRESIGHT_TRANSPORT_WIRE(CompressedImageMessage, sensor_msgs_msg_dds__CompressedImage_)
PRESIGHT_TRANSPORT_WIRE(CameraInfoMessage, sensor_msgs_msg_dds__CameraInfo_)
PRESIGHT_TRANSPORT_WIRE(PoseStampedMessage, geometry_msgs_msg_dds__PoseStamped_)
PRESIGHT_TRANSPORT_WIRE(SetpointMessage, presight_msgs_msg_dds__Setpoint_)
PRESIGHT_TRANSPORT_WIRE(TaskRequestMessage, presight_msgs_msg_dds__TaskRequest_)
PRESIGHT_TRANSPORT_WIRE(TaskStatusMessage, presight_msgs_msg_dds__TaskStatus_)
PRESIGHT_TRANSPORT_WIRE(ClockSyncMessage, presight_msgs_msg_dds__ClockSync_)
PRESIGHT_TRANSPORT_WIRE(AccuracyMessage, presight_msgs_msg_dds__Accuracy_)
PRESIGHT_TRANSPORT_WIRE(ImageReceiptMessage, presight_msgs_msg_dds__ImageReceipt_)
PRESIGHT_TRANSPORT_WIRE(SiteStatusMessage, presight_msgs_msg_dds__SiteStatus_)
PRESIGHT_TRANSPORT_WIRE(ModelUpdateMessage, presight_msgs_msg_dds__ModelUpdate_)
PRESIGHT_TRANSPORT_WIRE(TexturePatchMessage, presight_msgs_msg_dds__TexturePatch_)
#undef PRESIGHT_TRANSPORT_WIRE

}  // namespace presight::transport::internal
