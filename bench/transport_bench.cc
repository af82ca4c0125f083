// Costs of the transport path: one recorded row (Recorder::Append of a joint state and of a 40 kB
// JPEG), JPEG coding and decoding of a 640x480 camera image, and DDS latency between two participants
// of one process on the loopback configuration: setpoints at 1 kHz and camera images at 30 Hz
// (write -> take with a waitset, p50 and p99).
//
//   build/default/bench/transport_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "presight/image/image_io.h"
#include "presight/image/test_pattern.h"
#include "presight/transport/dds.h"
#include "presight/transport/image_messages.h"
#include "presight/transport/recording.h"
#include "presight/transport/topics.h"

namespace presight::transport {
namespace {

// The camera-like test picture (image/test_pattern.h), made once.
const Image& CameraImage() {
  static const Image image = CameraTestPattern();
  return image;
}

JointStateMessage JointState() {
  JointStateMessage m;
  m.header.frame_id = "base";
  m.names = {"joint1", "joint2", "joint3", "joint4", "joint5", "joint6"};
  m.positions = {0.1, -0.2, 0.3, 0.4, -0.5, 0.6};
  m.velocities = {0.01, 0.02, 0.03, 0.04, 0.05, 0.06};
  m.efforts = {1, 2, 3, 4, 5, 6};
  return m;
}

CompressedImageMessage Jpeg40kB() {
  CompressedImageMessage m;
  m.header.frame_id = "camera";
  m.format = "jpeg";
  m.data.resize(40000);
  std::mt19937 rng(3);
  for (uint8_t& b : m.data) b = static_cast<uint8_t>(rng());
  return m;
}

std::string BenchFile(const char* name) {
  return (std::filesystem::temp_directory_path() / ("presight_transport_bench_" + std::to_string(getpid()) + name))
      .string();
}

// One Append per iteration; the automatic commits every kRecorderFlushRows rows (or 0.5 s) are part
// of the per-row cost.
template <typename Message>
void AppendRows(benchmark::State& state, const Message& message, const std::string& topic) {
  const std::string path = BenchFile(".presight");
  {
    auto recorder = Recorder::Create(path, {{"bench", "transport"}}, /*overwrite=*/true);
    if (!recorder.ok()) {
      state.SkipWithError(recorder.error().message().c_str());
      return;
    }
    int64_t ns = 0;
    for (auto _ : state) {
      if (!recorder->Append(topic, SiteTime(Duration(ns += 1000000)), message).ok()) {
        state.SkipWithError("append failed");
        break;
      }
    }
    (void)recorder->Flush();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::filesystem::remove(path);
  std::filesystem::remove(path + "-wal");
  std::filesystem::remove(path + "-shm");
}

void BM_RecorderAppendJointState(benchmark::State& state) {
  AppendRows(state, JointState(), kJointStateTopic);
}
BENCHMARK(BM_RecorderAppendJointState)->Unit(benchmark::kMicrosecond);

void BM_RecorderAppendJpeg40kB(benchmark::State& state) {
  AppendRows(state, Jpeg40kB(), kCameraCompressedTopic);
}
BENCHMARK(BM_RecorderAppendJpeg40kB)->Unit(benchmark::kMicrosecond);

void BM_JpegEncode640x480(benchmark::State& state) {
  const Image& image = CameraImage();
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto coded = EncodeJpeg(image, static_cast<int>(state.range(0)));
    bytes = coded->size();
    benchmark::DoNotOptimize(coded);
  }
  state.counters["kB"] = static_cast<double>(bytes) / 1e3;
}
BENCHMARK(BM_JpegEncode640x480)->Arg(85)->Arg(50)->Unit(benchmark::kMillisecond);

void BM_JpegDecode640x480(benchmark::State& state) {
  const std::vector<uint8_t> coded = *EncodeJpeg(CameraImage(), 85);
  for (auto _ : state) {
    auto image = DecodeJpeg(coded);
    benchmark::DoNotOptimize(image);
  }
}
BENCHMARK(BM_JpegDecode640x480)->Unit(benchmark::kMillisecond);

// --- DDS between two participants of this process on the loopback configuration. ---

uint32_t BenchDomain() {
  return static_cast<uint32_t>(getpid() % 200 + 20);
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(std::lround(p * static_cast<double>(values.size() - 1)));
  return values[index];
}

// Writes `count` messages at `rate_hz` from one participant, each taken by a reader in the other
// (Take waits on the reader's waitset) before the next; records write -> take latencies [us].
template <typename Message, typename Make>
void Exchange(benchmark::State& state, const std::string& topic, const QosProfile& qos, int count, double rate_hz,
              Make make) {
  auto site = Participant::Create(BenchDomain(), LoopbackConfiguration());
  auto operator_station = Participant::Create(BenchDomain(), LoopbackConfiguration());
  if (!site.ok() || !operator_station.ok()) {
    state.SkipWithError("no DDS participant");
    return;
  }
  auto writer = Writer<Message>::Create(*site, topic, qos);
  auto reader = Reader<Message>::Create(*operator_station, topic, qos);
  if (!writer.ok() || !reader.ok() || !writer->WaitForReaders(1, std::chrono::seconds(5)).ok()) {
    state.SkipWithError("no DDS match");
    return;
  }
  std::vector<double> latencies_us;
  int lost = 0;
  const auto period =
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  for (auto _ : state) {
    latencies_us.clear();
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < count; ++i) {
      std::this_thread::sleep_until(next);
      next += period;
      Message message = make(i);
      const auto start = std::chrono::steady_clock::now();
      if (!writer->Write(message).ok()) {
        ++lost;
        continue;
      }
      auto taken = reader->Take(std::chrono::milliseconds(100), 1);
      const auto end = std::chrono::steady_clock::now();
      if (!taken.ok() || taken->samples.empty()) {
        ++lost;
        continue;
      }
      latencies_us.push_back(std::chrono::duration<double, std::micro>(end - start).count());
    }
  }
  state.counters["p50_us"] = Percentile(latencies_us, 0.5);
  state.counters["p99_us"] = Percentile(latencies_us, 0.99);
  state.counters["max_us"] = Percentile(latencies_us, 1.0);
  state.counters["lost"] = lost;
  state.counters["received_per_s"] = static_cast<double>(latencies_us.size()) / (count / rate_hz);
}

void BM_DdsSetpoint1kHz(benchmark::State& state) {
  Exchange<SetpointMessage>(state, kSetpointTopic, SetpointQos(), 2000, 1000.0, [](int i) {
    SetpointMessage m;
    m.sequence_number = static_cast<uint64_t>(i);
    m.site_time = SiteTime(std::chrono::milliseconds(i));
    m.positions.assign(6, 0.1 * i);
    m.velocities.assign(6, 0.0);
    m.accelerations.assign(6, 0.0);
    return m;
  });
}
BENCHMARK(BM_DdsSetpoint1kHz)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DdsJpegImage30Hz(benchmark::State& state) {
  const CompressedImageMessage jpeg = *ToJpegMessage(CameraImage(), Header{}, 85);
  state.counters["image_kB"] = static_cast<double>(jpeg.data.size()) / 1e3;
  Exchange<CompressedImageMessage>(state, kCameraCompressedTopic, ImageQos(), 90, 30.0, [&](int i) {
    CompressedImageMessage m = jpeg;
    m.header.stamp = SiteTime(std::chrono::milliseconds(33 * i));
    return m;
  });
}
BENCHMARK(BM_DdsJpegImage30Hz)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DdsRawImage30Hz(benchmark::State& state) {
  const ImageMessage raw = *ToImageMessage(CameraImage(), Header{});
  state.counters["image_kB"] = static_cast<double>(raw.data.size()) / 1e3;
  Exchange<ImageMessage>(state, kCameraImageTopic, ImageQos(), 90, 30.0, [&](int i) {
    ImageMessage m = raw;
    m.header.stamp = SiteTime(std::chrono::milliseconds(33 * i));
    return m;
  });
}
BENCHMARK(BM_DdsRawImage30Hz)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace presight::transport

BENCHMARK_MAIN();
