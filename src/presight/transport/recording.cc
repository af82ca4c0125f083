#include "presight/transport/recording.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sqlite3.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <limits>
#include <system_error>
#include <utility>

namespace presight::transport {

namespace {

// "PRSR": PRAGMA application_id of a presight recording.
constexpr int32_t kApplicationId = 0x50525352;
// The first byte of every payload: the version of the message encoding.
constexpr uint8_t kPayloadVersion = 1;

// ---------------------------------------------------------------------------------------------
// The payload encoding: little-endian scalars, counts as uint32 followed by the elements.

class Encoder {
 public:
  explicit Encoder(std::vector<uint8_t>& out) : out_(out) { out_.clear(); }

  void U8(uint8_t v) { out_.push_back(v); }
  void Bool(bool v) { U8(v ? 1 : 0); }
  void U32(uint32_t v) { PutLittleEndian(v); }
  void U64(uint64_t v) { PutLittleEndian(v); }
  void I64(int64_t v) { PutLittleEndian(static_cast<uint64_t>(v)); }
  void F64(double v) { PutLittleEndian(std::bit_cast<uint64_t>(v)); }
  void Time(SiteTime t) { I64(t.time_since_epoch().count()); }
  void Count(std::size_t n) {
    PRESIGHT_CHECK(n <= std::numeric_limits<uint32_t>::max(), "an array too long for a recording");
    U32(static_cast<uint32_t>(n));
  }
  void String(std::string_view s) {
    Count(s.size());
    out_.insert(out_.end(), s.begin(), s.end());
  }
  void Bytes(const std::vector<uint8_t>& bytes) {
    Count(bytes.size());
    out_.insert(out_.end(), bytes.begin(), bytes.end());
  }
  void Strings(const std::vector<std::string>& strings) {
    Count(strings.size());
    for (const std::string& s : strings) String(s);
  }
  void Doubles(const double* values, std::size_t n) {
    if constexpr (std::endian::native == std::endian::little) {
      const std::size_t at = out_.size();
      out_.resize(at + n * sizeof(double));
      if (n > 0) std::memcpy(out_.data() + at, values, n * sizeof(double));
    } else {
      for (std::size_t i = 0; i < n; ++i) F64(values[i]);
    }
  }
  void DoubleVector(const std::vector<double>& values) {
    Count(values.size());
    Doubles(values.data(), values.size());
  }
  template <std::size_t N>
  void DoubleArray(const std::array<double, N>& values) {
    Doubles(values.data(), N);
  }
  void U32Vector(const std::vector<uint32_t>& values) {
    Count(values.size());
    for (uint32_t v : values) U32(v);
  }
  void Header(const transport::Header& header) {
    Time(header.stamp);
    String(header.frame_id);
  }

 private:
  template <typename T>
  void PutLittleEndian(T v) {
    uint8_t bytes[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i) bytes[i] = static_cast<uint8_t>(v >> (8 * i));
    out_.insert(out_.end(), bytes, bytes + sizeof(T));
  }

  std::vector<uint8_t>& out_;
};

// Reads what Encoder wrote. The first failure (too few bytes, an invalid value) is kept, with the
// field and the offset; later reads return zeros and change nothing.
class Decoder {
 public:
  Decoder(const uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

  uint8_t U8(std::string_view field) {
    const uint8_t* p = Take(1, field);
    return p != nullptr ? *p : 0;
  }
  bool Bool(std::string_view field) {
    const std::size_t at = offset_;
    const uint8_t v = U8(field);
    if (v > 1) Fail(fmt::format("field '{}' at offset {} is {}, not a bool (0 or 1)", field, at, v));
    return v == 1;
  }
  uint32_t U32(std::string_view field) { return GetLittleEndian<uint32_t>(field); }
  uint64_t U64(std::string_view field) { return GetLittleEndian<uint64_t>(field); }
  int64_t I64(std::string_view field) { return static_cast<int64_t>(GetLittleEndian<uint64_t>(field)); }
  double F64(std::string_view field) { return std::bit_cast<double>(GetLittleEndian<uint64_t>(field)); }
  SiteTime Time(std::string_view field) { return SiteTime(Duration(I64(field))); }

  // A count of elements of at least `element_bytes` each; more than the bytes left can hold fails
  // (so that a garbled count never allocates).
  std::size_t Count(std::string_view field, std::size_t element_bytes) {
    const std::size_t at = offset_;
    const std::size_t n = U32(field);
    if (ok() && element_bytes > 0 && n > (size_ - offset_) / element_bytes) {
      Fail(
          fmt::format("payload truncated or garbled: field '{}' at offset {} counts {} elements of {} bytes; only {} "
                      "bytes are left",
                      field, at, n, element_bytes, size_ - offset_));
      return 0;
    }
    return n;
  }
  void String(std::string_view field, std::string& out) {
    const std::size_t n = Count(field, 1);
    const uint8_t* p = Take(n, field);
    if (p != nullptr) out.assign(reinterpret_cast<const char*>(p), n);
  }
  void Bytes(std::string_view field, std::vector<uint8_t>& out) {
    const std::size_t n = Count(field, 1);
    const uint8_t* p = Take(n, field);
    if (p != nullptr) out.assign(p, p + n);
  }
  void Strings(std::string_view field, std::vector<std::string>& out) {
    const std::size_t n = Count(field, 4);
    out.resize(n);
    for (std::string& s : out) String(field, s);
  }
  void Doubles(std::string_view field, double* values, std::size_t n) {
    const uint8_t* p = Take(n * sizeof(double), field);
    if (p == nullptr) return;
    if constexpr (std::endian::native == std::endian::little) {
      if (n > 0) std::memcpy(values, p, n * sizeof(double));
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        uint64_t bits = 0;
        for (std::size_t b = 0; b < 8; ++b) bits |= static_cast<uint64_t>(p[8 * i + b]) << (8 * b);
        values[i] = std::bit_cast<double>(bits);
      }
    }
  }
  void DoubleVector(std::string_view field, std::vector<double>& out) {
    const std::size_t n = Count(field, sizeof(double));
    out.resize(n);
    Doubles(field, out.data(), n);
  }
  template <std::size_t N>
  void DoubleArray(std::string_view field, std::array<double, N>& out) {
    Doubles(field, out.data(), N);
  }
  void U32Vector(std::string_view field, std::vector<uint32_t>& out) {
    const std::size_t n = Count(field, 4);
    out.resize(n);
    for (uint32_t& v : out) v = U32(field);
  }
  void Header(transport::Header& header) {
    header.stamp = Time("header.stamp");
    String("header.frame_id", header.frame_id);
  }

  // Fails when bytes are left over.
  void Finish() {
    if (ok() && offset_ != size_) {
      Fail(fmt::format("{} trailing bytes after the message (payload of {} bytes)", size_ - offset_, size_));
    }
  }

 private:
  const uint8_t* Take(std::size_t n, std::string_view field) {
    if (!ok()) return nullptr;
    if (n > size_ - offset_) {
      Fail(fmt::format("payload truncated: field '{}' needs {} bytes at offset {}, {} are left", field, n, offset_,
                       size_ - offset_));
      return nullptr;
    }
    const uint8_t* p = data_ + offset_;
    offset_ += n;
    return p;
  }
  template <typename T>
  T GetLittleEndian(std::string_view field) {
    const uint8_t* p = Take(sizeof(T), field);
    if (p == nullptr) return 0;
    T v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(static_cast<T>(p[i]) << (8 * i));
    return v;
  }
  void Fail(std::string message) {
    if (ok()) error_ = std::move(message);
  }

  const uint8_t* data_;
  std::size_t size_;
  std::size_t offset_ = 0;
  std::string error_;
};

// ---------------------------------------------------------------------------------------------
// One codec per message struct: its ROS 2 type name and its fields in the order of messages.h.

template <typename Message>
struct Codec;

template <>
struct Codec<JointStateMessage> {
  static constexpr std::string_view kType = "sensor_msgs/msg/JointState";
  static void Encode(const JointStateMessage& m, Encoder& e) {
    e.Header(m.header);
    e.Strings(m.names);
    e.DoubleVector(m.positions);
    e.DoubleVector(m.velocities);
    e.DoubleVector(m.efforts);
  }
  static void Decode(Decoder& d, JointStateMessage& m) {
    d.Header(m.header);
    d.Strings("names", m.names);
    d.DoubleVector("positions", m.positions);
    d.DoubleVector("velocities", m.velocities);
    d.DoubleVector("efforts", m.efforts);
  }
};

template <>
struct Codec<ImageMessage> {
  static constexpr std::string_view kType = "sensor_msgs/msg/Image";
  static void Encode(const ImageMessage& m, Encoder& e) {
    e.Header(m.header);
    e.U32(m.height);
    e.U32(m.width);
    e.String(m.encoding);
    e.Bool(m.is_bigendian);
    e.U32(m.step);
    e.Bytes(m.data);
  }
  static void Decode(Decoder& d, ImageMessage& m) {
    d.Header(m.header);
    m.height = d.U32("height");
    m.width = d.U32("width");
    d.String("encoding", m.encoding);
    m.is_bigendian = d.Bool("is_bigendian");
    m.step = d.U32("step");
    d.Bytes("data", m.data);
  }
};

template <>
struct Codec<CompressedImageMessage> {
  static constexpr std::string_view kType = "sensor_msgs/msg/CompressedImage";
  static void Encode(const CompressedImageMessage& m, Encoder& e) {
    e.Header(m.header);
    e.String(m.format);
    e.Bytes(m.data);
  }
  static void Decode(Decoder& d, CompressedImageMessage& m) {
    d.Header(m.header);
    d.String("format", m.format);
    d.Bytes("data", m.data);
  }
};

template <>
struct Codec<CameraInfoMessage> {
  static constexpr std::string_view kType = "sensor_msgs/msg/CameraInfo";
  static void Encode(const CameraInfoMessage& m, Encoder& e) {
    e.Header(m.header);
    e.U32(m.height);
    e.U32(m.width);
    e.String(m.distortion_model);
    e.DoubleVector(m.d);
    e.DoubleArray(m.k);
    e.DoubleArray(m.r);
    e.DoubleArray(m.p);
    e.U32(m.binning_x);
    e.U32(m.binning_y);
    e.U32(m.roi.x_offset);
    e.U32(m.roi.y_offset);
    e.U32(m.roi.height);
    e.U32(m.roi.width);
    e.Bool(m.roi.do_rectify);
  }
  static void Decode(Decoder& d, CameraInfoMessage& m) {
    d.Header(m.header);
    m.height = d.U32("height");
    m.width = d.U32("width");
    d.String("distortion_model", m.distortion_model);
    d.DoubleVector("d", m.d);
    d.DoubleArray("k", m.k);
    d.DoubleArray("r", m.r);
    d.DoubleArray("p", m.p);
    m.binning_x = d.U32("binning_x");
    m.binning_y = d.U32("binning_y");
    m.roi.x_offset = d.U32("roi.x_offset");
    m.roi.y_offset = d.U32("roi.y_offset");
    m.roi.height = d.U32("roi.height");
    m.roi.width = d.U32("roi.width");
    m.roi.do_rectify = d.Bool("roi.do_rectify");
  }
};

template <>
struct Codec<PoseStampedMessage> {
  static constexpr std::string_view kType = "geometry_msgs/msg/PoseStamped";
  static void Encode(const PoseStampedMessage& m, Encoder& e) {
    e.Header(m.header);
    e.DoubleArray(m.position);
    e.DoubleArray(m.orientation_xyzw);
  }
  static void Decode(Decoder& d, PoseStampedMessage& m) {
    d.Header(m.header);
    d.DoubleArray("position", m.position);
    d.DoubleArray("orientation_xyzw", m.orientation_xyzw);
  }
};

template <>
struct Codec<SetpointMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/Setpoint";
  static void Encode(const SetpointMessage& m, Encoder& e) {
    e.U64(m.sequence_number);
    e.Time(m.site_time);
    e.DoubleVector(m.positions);
    e.DoubleVector(m.velocities);
    e.DoubleVector(m.accelerations);
  }
  static void Decode(Decoder& d, SetpointMessage& m) {
    m.sequence_number = d.U64("sequence_number");
    m.site_time = d.Time("site_time");
    d.DoubleVector("positions", m.positions);
    d.DoubleVector("velocities", m.velocities);
    d.DoubleVector("accelerations", m.accelerations);
  }
};

template <>
struct Codec<TaskRequestMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/TaskRequest";
  static void Encode(const TaskRequestMessage& m, Encoder& e) {
    e.U64(m.sequence_number);
    e.String(m.name);
    e.Strings(m.arguments);
  }
  static void Decode(Decoder& d, TaskRequestMessage& m) {
    m.sequence_number = d.U64("sequence_number");
    d.String("name", m.name);
    d.Strings("arguments", m.arguments);
  }
};

template <>
struct Codec<TaskStatusMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/TaskStatus";
  static void Encode(const TaskStatusMessage& m, Encoder& e) {
    e.U64(m.acknowledged_sequence);
    e.U8(static_cast<uint8_t>(m.state));
    e.String(m.message);
  }
  static void Decode(Decoder& d, TaskStatusMessage& m) {
    m.acknowledged_sequence = d.U64("acknowledged_sequence");
    m.state = static_cast<TaskState>(d.U8("state"));  // the range is Validate's to check
    d.String("message", m.message);
  }
};

template <>
struct Codec<ClockSyncMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/ClockSync";
  static void Encode(const ClockSyncMessage& m, Encoder& e) {
    e.U64(m.client_id);
    e.U64(m.sequence_number);
    e.I64(m.t0_ns);
    e.I64(m.t1_ns);
    e.I64(m.t2_ns);
    e.I64(m.t3_ns);
  }
  static void Decode(Decoder& d, ClockSyncMessage& m) {
    m.client_id = d.U64("client_id");
    m.sequence_number = d.U64("sequence_number");
    m.t0_ns = d.I64("t0_ns");
    m.t1_ns = d.I64("t1_ns");
    m.t2_ns = d.I64("t2_ns");
    m.t3_ns = d.I64("t3_ns");
  }
};

template <>
struct Codec<AccuracyMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/Accuracy";
  static void Encode(const AccuracyMessage& m, Encoder& e) {
    e.Time(m.site_time);
    e.F64(m.psnr);
    e.F64(m.ssim);
    e.U32Vector(m.changed_part_ids);
  }
  static void Decode(Decoder& d, AccuracyMessage& m) {
    m.site_time = d.Time("site_time");
    m.psnr = d.F64("psnr");
    m.ssim = d.F64("ssim");
    d.U32Vector("changed_part_ids", m.changed_part_ids);
  }
};

template <>
struct Codec<ImageReceiptMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/ImageReceipt";
  static void Encode(const ImageReceiptMessage& m, Encoder& e) {
    e.Time(m.image_time);
    e.Time(m.received_time);
    e.U32(m.bytes);
  }
  static void Decode(Decoder& d, ImageReceiptMessage& m) {
    m.image_time = d.Time("image_time");
    m.received_time = d.Time("received_time");
    m.bytes = d.U32("bytes");
  }
};

template <>
struct Codec<SiteStatusMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/SiteStatus";
  static void Encode(const SiteStatusMessage& m, Encoder& e) {
    e.Time(m.site_time);
    e.String(m.mode);
    e.Bool(m.armed);
    e.U64(m.last_setpoint);
    e.U64(m.setpoints_refused);
    e.U32(m.deadman_stops);
    e.String(m.message);
  }
  static void Decode(Decoder& d, SiteStatusMessage& m) {
    m.site_time = d.Time("site_time");
    d.String("mode", m.mode);
    m.armed = d.Bool("armed");
    m.last_setpoint = d.U64("last_setpoint");
    m.setpoints_refused = d.U64("setpoints_refused");
    m.deadman_stops = d.U32("deadman_stops");
    d.String("message", m.message);
  }
};

template <>
struct Codec<ModelUpdateMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/ModelUpdate";
  static void Encode(const ModelUpdateMessage& m, Encoder& e) {
    e.Time(m.site_time);
    e.String(m.object);
    e.String(m.parent);
    for (double v : m.position) e.F64(v);
    for (double v : m.orientation_xyzw) e.F64(v);
    e.F64(m.position_sigma);
    e.F64(m.angle_sigma);
    e.String(m.source);
  }
  static void Decode(Decoder& d, ModelUpdateMessage& m) {
    m.site_time = d.Time("site_time");
    d.String("object", m.object);
    d.String("parent", m.parent);
    for (double& v : m.position) v = d.F64("position");
    for (double& v : m.orientation_xyzw) v = d.F64("orientation");
    m.position_sigma = d.F64("position_sigma");
    m.angle_sigma = d.F64("angle_sigma");
    d.String("source", m.source);
  }
};

template <>
struct Codec<TexturePatchMessage> {
  static constexpr std::string_view kType = "presight_msgs/msg/TexturePatch";
  static void Encode(const TexturePatchMessage& m, Encoder& e) {
    e.Time(m.site_time);
    e.U32(m.part_id);
    e.U32(m.x);
    e.U32(m.y);
    e.U32(m.width);
    e.U32(m.height);
    e.String(m.format);
    e.Bytes(m.data);
  }
  static void Decode(Decoder& d, TexturePatchMessage& m) {
    m.site_time = d.Time("site_time");
    m.part_id = d.U32("part_id");
    m.x = d.U32("x");
    m.y = d.U32("y");
    m.width = d.U32("width");
    m.height = d.U32("height");
    d.String("format", m.format);
    d.Bytes("data", m.data);
  }
};

// ---------------------------------------------------------------------------------------------
// SQLite helpers.

Error SqliteError(sqlite3* db, const std::string& path, std::string_view what, ErrorCode code = ErrorCode::kIo) {
  const int rc = db != nullptr ? sqlite3_extended_errcode(db) : SQLITE_ERROR;
  const char* message = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  return Error(code, fmt::format("recording '{}': {}: {} (SQLite code {})", path, what, message, rc));
}

Status Exec(sqlite3* db, const std::string& path, const char* sql) {
  if (sqlite3_exec(db, sql, nullptr, nullptr, nullptr) != SQLITE_OK) {
    return SqliteError(db, path, fmt::format("executing '{}'", sql));
  }
  return OkStatus();
}

// A prepared statement, finalized on destruction.
class Statement {
 public:
  Statement() = default;
  Statement(Statement&& other) noexcept : stmt_(std::exchange(other.stmt_, nullptr)) {}
  Statement& operator=(Statement&& other) noexcept {
    std::swap(stmt_, other.stmt_);
    return *this;
  }
  ~Statement() { sqlite3_finalize(stmt_); }

  static Result<Statement> Prepare(sqlite3* db, const std::string& path, std::string_view sql,
                                   ErrorCode code = ErrorCode::kIo) {
    Statement s;
    if (sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT, &s.stmt_,
                           nullptr) != SQLITE_OK) {
      return SqliteError(db, path, fmt::format("preparing '{}'", sql), code);
    }
    return s;
  }
  sqlite3_stmt* get() const { return stmt_; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

int BindText(sqlite3_stmt* stmt, int index, std::string_view text) {
  return sqlite3_bind_text(stmt, index, text.data(), static_cast<int>(text.size()), SQLITE_STATIC);
}

// Removes `path` if it exists. Error kIo.
Status RemoveIfPresent(const std::string& path) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (ec) return Error(ErrorCode::kIo, fmt::format("recording '{}': cannot remove it: {}", path, ec.message()));
  return OkStatus();
}

}  // namespace

// ---------------------------------------------------------------------------------------------

namespace internal {

struct RecorderState {
  std::string path;
  sqlite3* db = nullptr;
  Statement insert;
  Statement set_metadata;
  bool in_transaction = false;
  std::size_t batch_rows = 0;
  std::size_t batch_bytes = 0;
  MonotonicTime batch_start;
  int64_t rows = 0;
  std::vector<uint8_t> payload;  // the encoding buffer, reused from row to row

  ~RecorderState() {
    insert = Statement();
    set_metadata = Statement();
    if (db != nullptr) {
      // Delete the (empty) journal file, so that a closed recording is one file.
      if (sqlite3_exec(db, "PRAGMA journal_mode=DELETE", nullptr, nullptr, nullptr) != SQLITE_OK) {
        spdlog::warn("recording '{}': removing the journal: {}", path, sqlite3_errmsg(db));
      }
      sqlite3_close(db);
    }
  }

  Status Begin() {
    if (in_transaction) return OkStatus();
    PRESIGHT_TRY(Exec(db, path, "BEGIN"));
    in_transaction = true;
    batch_rows = 0;
    batch_bytes = 0;
    batch_start = MonotonicClock::now();
    return OkStatus();
  }

  Status Commit() {
    if (!in_transaction) return OkStatus();
    PRESIGHT_TRY(Exec(db, path, "COMMIT"));
    in_transaction = false;
    return OkStatus();
  }
};

struct RecordingState {
  std::string path;
  sqlite3* db = nullptr;
  std::map<std::string, std::string> metadata;

  ~RecordingState() {
    if (db != nullptr) sqlite3_close(db);
  }
};

}  // namespace internal

// ---------------------------------------------------------------------------------------------
// Recorder.

Recorder::Recorder(std::unique_ptr<internal::RecorderState> state) : state_(std::move(state)) {}
Recorder::Recorder(Recorder&& other) noexcept = default;
Recorder& Recorder::operator=(Recorder&& other) noexcept {
  if (this != &other) {
    if (state_ != nullptr) {
      const Status flushed = Flush();
      if (!flushed.ok()) spdlog::error("{}", flushed.error().message());
    }
    state_ = std::move(other.state_);
  }
  return *this;
}

Recorder::~Recorder() {
  if (state_ == nullptr) return;
  const Status flushed = Flush();
  if (!flushed.ok()) spdlog::error("{}", flushed.error().message());
}

Result<Recorder> Recorder::Create(const std::string& path, const std::map<std::string, std::string>& metadata,
                                  bool overwrite) {
  if (path.empty()) return Error(ErrorCode::kInvalidArgument, "recording: the file name is empty");
  if (overwrite) {
    for (const char* suffix : {"", "-journal", "-wal", "-shm"}) PRESIGHT_TRY(RemoveIfPresent(path + suffix));
  }
  // O_EXCL: an existing file is refused atomically.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    if (err == EEXIST) {
      return Error(ErrorCode::kRefused,
                   fmt::format("recording '{}': the file exists (refusing to overwrite it without overwrite)", path));
    }
    return Error(ErrorCode::kIo, fmt::format("recording '{}': cannot create it: {}", path, std::strerror(err)));
  }
  ::close(fd);

  auto state = std::make_unique<internal::RecorderState>();
  state->path = path;
  auto fail = [&](Error error) -> Error {
    state.reset();
    (void)RemoveIfPresent(path);
    (void)RemoveIfPresent(path + "-journal");
    return error;
  };
  if (sqlite3_open_v2(path.c_str(), &state->db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    return fail(SqliteError(state->db, path, "opening"));
  }
  const std::string setup = fmt::format(
      "PRAGMA application_id={};"
      "PRAGMA user_version={};"
      "PRAGMA page_size=65536;"
      "PRAGMA journal_mode=TRUNCATE;"
      "PRAGMA synchronous=NORMAL;"
      "PRAGMA cache_size=-16384;"
      "BEGIN;"
      "CREATE TABLE metadata(key TEXT PRIMARY KEY NOT NULL, value TEXT NOT NULL);"
      "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic TEXT NOT NULL, type TEXT NOT NULL,"
      " received_ns INTEGER NOT NULL, payload BLOB NOT NULL);"
      "CREATE INDEX messages_by_topic ON messages(topic, id);",
      kApplicationId, kRecordingFormatVersion);
  if (Status s = Exec(state->db, path, setup.c_str()); !s.ok()) return fail(s.error());
  state->in_transaction = true;

  auto insert = Statement::Prepare(state->db, path,
                                   "INSERT INTO messages(topic, type, received_ns, payload) VALUES (?1, ?2, ?3, ?4)");
  if (!insert.ok()) return fail(insert.error());
  state->insert = std::move(*insert);
  auto set_metadata =
      Statement::Prepare(state->db, path, "INSERT OR REPLACE INTO metadata(key, value) VALUES (?1, ?2)");
  if (!set_metadata.ok()) return fail(set_metadata.error());
  state->set_metadata = std::move(*set_metadata);

  Recorder recorder(std::move(state));
  for (const auto& [key, value] : metadata) {
    if (Status s = recorder.SetMetadata(key, value); !s.ok()) {
      state = std::move(recorder.state_);
      return fail(s.error());
    }
  }
  if (Status s = recorder.Flush(); !s.ok()) {
    state = std::move(recorder.state_);
    return fail(s.error());
  }
  return recorder;
}

const std::string& Recorder::path() const {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recorder");
  return state_->path;
}

int64_t Recorder::rows_appended() const {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recorder");
  return state_->rows;
}

Status Recorder::SetMetadata(const std::string& key, const std::string& value) {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recorder");
  PRESIGHT_TRY(state_->Begin());
  sqlite3_stmt* stmt = state_->set_metadata.get();
  BindText(stmt, 1, key);
  BindText(stmt, 2, value);
  const int rc = sqlite3_step(stmt);
  sqlite3_reset(stmt);
  sqlite3_clear_bindings(stmt);
  if (rc != SQLITE_DONE) return SqliteError(state_->db, state_->path, fmt::format("setting metadata '{}'", key));
  return OkStatus();
}

Status Recorder::Flush() {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recorder");
  return state_->Commit();
}

template <typename Message>
Status Recorder::Append(std::string_view topic, SiteTime received, const Message& message) {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recorder");
  if (topic.empty()) {
    return Error(ErrorCode::kInvalidArgument, fmt::format("recording '{}': append with an empty topic", state_->path));
  }
  if (Status valid = Validate(message); !valid.ok()) {
    return valid.error().WithContext(fmt::format("recording '{}': appending on '{}'", state_->path, topic));
  }
  Encoder encoder(state_->payload);
  encoder.U8(kPayloadVersion);
  Codec<Message>::Encode(message, encoder);
  return AppendPayload(topic, Codec<Message>::kType, received);
}

Status Recorder::AppendPayload(std::string_view topic, std::string_view type, SiteTime received) {
  internal::RecorderState& s = *state_;
  PRESIGHT_TRY(s.Begin());
  sqlite3_stmt* stmt = s.insert.get();
  BindText(stmt, 1, topic);
  BindText(stmt, 2, type);
  sqlite3_bind_int64(stmt, 3, received.time_since_epoch().count());
  sqlite3_bind_blob64(stmt, 4, s.payload.data(), s.payload.size(), SQLITE_STATIC);
  const int rc = sqlite3_step(stmt);
  sqlite3_reset(stmt);
  sqlite3_clear_bindings(stmt);
  if (rc != SQLITE_DONE) return SqliteError(s.db, s.path, fmt::format("appending a row on '{}'", topic));
  ++s.rows;
  ++s.batch_rows;
  s.batch_bytes += s.payload.size();
  if (s.batch_rows >= kRecorderFlushRows || s.batch_bytes >= kRecorderFlushBytes ||
      MonotonicClock::now() - s.batch_start >= kRecorderFlushInterval) {
    PRESIGHT_TRY(s.Commit());
  }
  return OkStatus();
}

// ---------------------------------------------------------------------------------------------
// Recording.

Recording::Recording(std::unique_ptr<internal::RecordingState> state) : state_(std::move(state)) {}
Recording::Recording(Recording&& other) noexcept = default;
Recording& Recording::operator=(Recording&& other) noexcept = default;
Recording::~Recording() = default;

Result<Recording> Recording::Open(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Error(ErrorCode::kNotFound, fmt::format("recording '{}': no such file", path));
  }
  auto state = std::make_unique<internal::RecordingState>();
  state->path = path;
  if (sqlite3_open_v2(path.c_str(), &state->db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    return SqliteError(state->db, path, "opening");
  }
  sqlite3* db = state->db;
  const auto pragma = [&](const char* name) -> Result<int64_t> {
    auto stmt = Statement::Prepare(db, path, fmt::format("PRAGMA {}", name), ErrorCode::kParse);
    if (!stmt.ok()) {
      if (sqlite3_errcode(db) == SQLITE_NOTADB) {
        return Error(ErrorCode::kParse,
                     fmt::format("recording '{}' is not a presight recording: not an SQLite database", path));
      }
      return stmt.error();
    }
    if (sqlite3_step(stmt->get()) != SQLITE_ROW) {
      if (sqlite3_errcode(db) == SQLITE_NOTADB) {
        return Error(ErrorCode::kParse,
                     fmt::format("recording '{}' is not a presight recording: not an SQLite database", path));
      }
      return SqliteError(db, path, fmt::format("reading PRAGMA {}", name), ErrorCode::kParse);
    }
    return sqlite3_column_int64(stmt->get(), 0);
  };
  PRESIGHT_ASSIGN_OR_RETURN(const int64_t application_id, pragma("application_id"));
  if (application_id != kApplicationId) {
    return Error(ErrorCode::kParse,
                 fmt::format("recording '{}' is not a presight recording: an SQLite database with application_id "
                             "{:#x} (a presight recording has {:#x})",
                             path, application_id, kApplicationId));
  }
  PRESIGHT_ASSIGN_OR_RETURN(const int64_t version, pragma("user_version"));
  if (version != kRecordingFormatVersion) {
    return Error(ErrorCode::kParse, fmt::format("recording '{}': format version {}; this build reads version {}", path,
                                                version, kRecordingFormatVersion));
  }
  constexpr std::string_view kMetadataSql = "SELECT key, value FROM metadata";
  PRESIGHT_ASSIGN_OR_RETURN(Statement metadata, Statement::Prepare(db, path, kMetadataSql, ErrorCode::kParse));
  int rc = 0;
  while ((rc = sqlite3_step(metadata.get())) == SQLITE_ROW) {
    const auto* key = reinterpret_cast<const char*>(sqlite3_column_text(metadata.get(), 0));
    const auto* value = reinterpret_cast<const char*>(sqlite3_column_text(metadata.get(), 1));
    state->metadata[key != nullptr ? key : ""] = value != nullptr ? value : "";
  }
  if (rc != SQLITE_DONE) return SqliteError(db, path, "reading the metadata", ErrorCode::kParse);
  // The messages table must be there, with its columns.
  PRESIGHT_TRY(Statement::Prepare(db, path, "SELECT id, topic, type, received_ns, payload FROM messages LIMIT 0",
                                  ErrorCode::kParse));
  return Recording(std::move(state));
}

const std::string& Recording::path() const {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recording");
  return state_->path;
}

const std::map<std::string, std::string>& Recording::metadata() const {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recording");
  return state_->metadata;
}

Result<std::vector<TopicSummary>> Recording::Topics() const {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recording");
  constexpr std::string_view kSql =
      "SELECT topic, type, COUNT(*), MIN(id) AS first FROM messages GROUP BY topic, type ORDER BY first";
  PRESIGHT_ASSIGN_OR_RETURN(Statement stmt, Statement::Prepare(state_->db, state_->path, kSql));
  std::vector<TopicSummary> topics;
  int rc = 0;
  while ((rc = sqlite3_step(stmt.get())) == SQLITE_ROW) {
    TopicSummary summary;
    const auto* topic = reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 0));
    const auto* type = reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 1));
    summary.topic = topic != nullptr ? topic : "";
    summary.type = type != nullptr ? type : "";
    summary.count = sqlite3_column_int64(stmt.get(), 2);
    topics.push_back(std::move(summary));
  }
  if (rc != SQLITE_DONE) return SqliteError(state_->db, state_->path, "listing the topics");
  return topics;
}

template <typename Message>
Result<std::vector<Recorded<Message>>> Recording::Read(std::string_view topic) const {
  PRESIGHT_CHECK(state_ != nullptr, "a moved-from Recording");
  const std::string& path = state_->path;
  constexpr std::string_view kSql = "SELECT id, type, received_ns, payload FROM messages WHERE topic = ?1 ORDER BY id";
  PRESIGHT_ASSIGN_OR_RETURN(Statement stmt, Statement::Prepare(state_->db, path, kSql));
  BindText(stmt.get(), 1, topic);
  std::vector<Recorded<Message>> out;
  int rc = 0;
  while ((rc = sqlite3_step(stmt.get())) == SQLITE_ROW) {
    const int64_t id = sqlite3_column_int64(stmt.get(), 0);
    const auto* type_text = reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 1));
    const std::string_view type = type_text != nullptr ? type_text : "";
    const auto where = [&]() { return fmt::format("recording '{}': topic '{}' row {}", path, topic, id); };
    if (type != Codec<Message>::kType) {
      return Error(ErrorCode::kInvalidArgument,
                   fmt::format("{}: holds {}, not {}", where(), type, Codec<Message>::kType));
    }
    if (sqlite3_column_type(stmt.get(), 3) != SQLITE_BLOB) {
      return Error(ErrorCode::kParse, fmt::format("{}: the payload is not a blob", where()));
    }
    const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(stmt.get(), 3));
    const auto size = static_cast<std::size_t>(sqlite3_column_bytes(stmt.get(), 3));
    Decoder decoder(data, size);
    const uint8_t version = decoder.U8("version");
    if (decoder.ok() && version != kPayloadVersion) {
      return Error(ErrorCode::kParse, fmt::format("{} ({}): payload encoding version {}; this build reads {}", where(),
                                                  type, version, kPayloadVersion));
    }
    Recorded<Message> recorded;
    recorded.received = SiteTime(Duration(sqlite3_column_int64(stmt.get(), 2)));
    Codec<Message>::Decode(decoder, recorded.message);
    decoder.Finish();
    if (!decoder.ok()) return Error(ErrorCode::kParse, fmt::format("{} ({}): {}", where(), type, decoder.error()));
    if (Status valid = Validate(recorded.message); !valid.ok()) return valid.error().WithContext(where());
    out.push_back(std::move(recorded));
  }
  if (rc != SQLITE_DONE) return SqliteError(state_->db, path, fmt::format("reading topic '{}'", topic));
  return out;
}

#define PRESIGHT_TRANSPORT_DEFINE_RECORDING(Message)                                     \
  template <>                                                                            \
  std::string_view RecordedTypeName<Message>() {                                         \
    return Codec<Message>::kType;                                                        \
  }                                                                                      \
  template Status Recorder::Append<Message>(std::string_view, SiteTime, const Message&); \
  template Result<std::vector<Recorded<Message>>> Recording::Read<Message>(std::string_view) const;
PRESIGHT_TRANSPORT_DEFINE_RECORDING(JointStateMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(ImageMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(CompressedImageMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(CameraInfoMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(PoseStampedMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(SetpointMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(TaskRequestMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(TaskStatusMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(ClockSyncMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(AccuracyMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(ImageReceiptMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(SiteStatusMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(ModelUpdateMessage)
PRESIGHT_TRANSPORT_DEFINE_RECORDING(TexturePatchMessage)
#undef PRESIGHT_TRANSPORT_DEFINE_RECORDING

}  // namespace presight::transport
