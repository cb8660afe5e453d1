/// Prophesee RAW files (Metavision `.raw`): the `%` header, then EVT 2.0 / 2.1 / 3.0 words,
/// read in blocks of kBlockBytes and decoded by aquaev/io/prophesee.hpp. Memory: one block and
/// its events. Times are the sensor's microsecond clock (t_ns = t_us * 1000).

#include <cstdio>
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/io/prophesee.hpp"

#include "camera_file.hpp"
#include "sources.hpp"

namespace aquaev::io::detail {

namespace {

constexpr std::size_t kBlockBytes = 128 << 10;            // bytes decoded per read()
constexpr std::size_t kHeaderBytes = 1 << 20;             // the header must end inside this
constexpr std::uint64_t kFirstEventScanBytes = 64 << 20;  // t_begin: look this far for an event

struct Closer {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, Closer>;

class RawFile final : public CameraFile {
 public:
  RawFile(const std::string& path, const CameraFileOptions& o) : path_(path) {
    f_.reset(std::fopen(path.c_str(), "rb"));
    if (!f_) throw InputError(fmt::format("{}: cannot open", path));
    std::string head(kHeaderBytes, '\0');
    head.resize(std::fread(head.data(), 1, head.size(), f_.get()));
    try {
      header_ = prophesee::parse_raw_header(head);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}", path, e.what()));
    }
    // A header reaching the end of the bytes read (a full buffer) was cut by it: more "% "
    // lines follow. Real headers are a few hundred bytes.
    if (head.size() == kHeaderBytes && header_.data_offset + 1024 > kHeaderBytes) {
      throw InputError(
          fmt::format("{}: the RAW header is longer than {} bytes", path, kHeaderBytes));
    }
    if (!header_.encoding) {
      throw InputError(fmt::format(
          "{}: the RAW header states no event encoding (no 'format' nor 'evt' line)", path));
    }
    prophesee::Encoding enc = *header_.encoding;
    const std::string_view data = std::string_view(head).substr(header_.data_offset);
    if (!header_.evt21_order_stated) {
      enc = prophesee::guess_evt21_order(
          {reinterpret_cast<const std::uint8_t*>(data.data()), data.size()});
      info_.note = fmt::format("EVT 2.1 word order not stated; {} found from the data",
                               prophesee::to_string(enc));
    }
    decoder_ = std::make_unique<prophesee::StreamDecoder>(enc);
    info_.format = "raw";
    info_.encoding = prophesee::to_string(enc);
    info_.events_name = path;
    info_.width = header_.width;
    info_.height = header_.height;
    info_.size_source = header_.width > 0 ? header_.geometry_source : "";
    sink_ = prophesee::Sink{nullptr, static_cast<std::uint32_t>(header_.width),
                            static_cast<std::uint32_t>(header_.height), o.drop_out_of_bounds,
                            &counts_.events};
    if (std::fseek(f_.get(), static_cast<long>(header_.data_offset), SEEK_SET) != 0)
      throw InputError(fmt::format("{}: cannot seek to the event data", path));
    find_first_time();
  }

  bool read(EventArray& events, std::vector<ImuSample>& /*imu*/) override {
    buf_.resize(kBlockBytes);
    const std::size_t n = std::fread(buf_.data(), 1, buf_.size(), f_.get());
    if (n == 0) {
      counts_.truncated_bytes = decoder_->pending_bytes();
      return false;
    }
    prophesee::Sink s = sink_;
    s.out = &events;
    decoder_->decode({buf_.data(), n}, s);
    ++counts_.blocks;
    return true;
  }

  [[nodiscard]] const prophesee::RawHeader& header() const { return header_; }

 private:
  /// info_.t_begin_ns: the first event's time, by a second decoder over the first blocks.
  void find_first_time() {
    File f(std::fopen(path_.c_str(), "rb"));
    if (!f || std::fseek(f.get(), static_cast<long>(header_.data_offset), SEEK_SET) != 0) return;
    prophesee::StreamDecoder d(decoder_->encoding());
    DecodeCounts c;
    EventArray ev;
    const prophesee::Sink s{&ev, 0, 0, false, &c};
    std::vector<std::uint8_t> b(kBlockBytes);
    for (std::uint64_t read = 0; read < kFirstEventScanBytes && ev.empty();) {
      const std::size_t n = std::fread(b.data(), 1, b.size(), f.get());
      if (n == 0) break;
      d.decode({b.data(), n}, s);
      read += n;
    }
    if (!ev.empty()) {
      info_.t_begin_ns = ev.front().t_ns;
      info_.begin_known = true;
    }
  }

  std::string path_;
  File f_;
  prophesee::RawHeader header_;
  std::unique_ptr<prophesee::StreamDecoder> decoder_;
  prophesee::Sink sink_;
  std::vector<std::uint8_t> buf_;
};

}  // namespace

std::unique_ptr<CameraFile> open_raw_file(const std::string& path, const CameraFileOptions& o) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(fmt::format("{}: no such RAW file", path));
  return std::make_unique<RawFile>(path, o);
}

}  // namespace aquaev::io::detail
