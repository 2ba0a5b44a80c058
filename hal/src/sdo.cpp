#include "flexarm/hal/sdo.hpp"

#include "flexarm/hal/bytes.hpp"

namespace flexarm::hal::sdo {

using canopen::DecodeStatus;

namespace {
constexpr std::uint8_t kLen = 8;  // SDO frames are always 8 bytes (CiA 301 7.2.4.3)

std::uint8_t size_bits(std::uint8_t size) {  // n (unused bytes) and s flag
  return size == 0 ? std::uint8_t{0} : static_cast<std::uint8_t>(((4u - size) << 2) | 0x01u);
}
std::uint8_t size_from(std::uint8_t b0) {
  return (b0 & 0x01u) != 0 ? static_cast<std::uint8_t>(4u - ((b0 >> 2) & 0x03u)) : std::uint8_t{0};
}
}  // namespace

CanFrame encode(canopen::NodeId node, bool to_server, const Message& m) {
  CanFrame f{};
  f.id = canopen::cob_id(to_server ? canopen::cob::kSdoRx : canopen::cob::kSdoTx, node);
  f.len = kLen;
  std::uint8_t b0 = 0;
  std::uint32_t data = m.data;
  switch (m.kind) {
    case Kind::kDownloadRequest: b0 = static_cast<std::uint8_t>(0x22u | size_bits(m.size)); break;
    case Kind::kDownloadResponse:
      b0 = 0x60;
      data = 0;
      break;
    case Kind::kUploadRequest:
      b0 = 0x40;
      data = 0;
      break;
    case Kind::kUploadResponse: b0 = static_cast<std::uint8_t>(0x42u | size_bits(m.size)); break;
    case Kind::kAbort: b0 = 0x80; break;
  }
  if ((m.kind == Kind::kDownloadRequest || m.kind == Kind::kUploadResponse) && m.size != 0 && m.size < 4) {
    data &= (1u << (8u * m.size)) - 1u;  // unused bytes are sent as 0
  }
  f.data[0] = b0;
  le::put_u16(&f.data[1], m.index);
  f.data[3] = m.sub;
  le::put_u32(&f.data[4], data);
  return f;
}

DecodeStatus decode(const CanFrame& f, canopen::NodeId node, bool to_server, Message& out) {
  const std::uint32_t id = canopen::cob_id(to_server ? canopen::cob::kSdoRx : canopen::cob::kSdoTx, node);
  if (f.id != id) return DecodeStatus::kWrongId;
  if (f.rtr) return DecodeStatus::kRtr;
  if (f.len != kLen) return DecodeStatus::kWrongLen;
  const std::uint8_t b0 = f.data[0];
  const unsigned cs = b0 >> 5;
  const bool expedited = (b0 & 0x02u) != 0;
  Message m{};
  m.index = le::get_u16(&f.data[1]);
  m.sub = f.data[3];
  m.data = le::get_u32(&f.data[4]);
  if (cs == 4) {
    m.kind = Kind::kAbort;
  } else if (to_server && cs == 1 && expedited) {
    m.kind = Kind::kDownloadRequest;
    m.size = size_from(b0);
  } else if (to_server && cs == 2) {
    m.kind = Kind::kUploadRequest;
    m.data = 0;
  } else if (!to_server && cs == 3) {
    m.kind = Kind::kDownloadResponse;
    m.data = 0;
  } else if (!to_server && cs == 2 && expedited) {
    m.kind = Kind::kUploadResponse;
    m.size = size_from(b0);
  } else {
    return DecodeStatus::kOutOfRange;  // segmented / block / reserved specifiers
  }
  if ((m.kind == Kind::kDownloadRequest || m.kind == Kind::kUploadResponse) && m.size != 0 && m.size < 4) {
    m.data &= (1u << (8u * m.size)) - 1u;
  }
  out = m;
  return DecodeStatus::kOk;
}

// ---- client
std::optional<CanFrame> Client::upload(canopen::NodeId node, std::uint16_t index, std::uint8_t sub,
                                       std::uint64_t now_ns) {
  if (busy()) return std::nullopt;
  node_ = node;
  pending_ = Kind::kUploadRequest;
  index_ = index;
  sub_ = sub;
  deadline_ns_ = now_ns + timeout_ns_;
  result_ = Result{Status::kBusy, 0, 0, 0};
  return encode(node, true, Message{Kind::kUploadRequest, index, sub, 0, 0});
}

std::optional<CanFrame> Client::download(canopen::NodeId node, std::uint16_t index, std::uint8_t sub,
                                         std::uint32_t data, std::uint8_t size, std::uint64_t now_ns) {
  if (busy() || size < 1 || size > 4) return std::nullopt;
  node_ = node;
  pending_ = Kind::kDownloadRequest;
  index_ = index;
  sub_ = sub;
  deadline_ns_ = now_ns + timeout_ns_;
  result_ = Result{Status::kBusy, 0, 0, 0};
  return encode(node, true, Message{Kind::kDownloadRequest, index, sub, size, data});
}

std::optional<CanFrame> Client::on_frame(const CanFrame& f) {
  if (!busy()) return std::nullopt;
  Message m{};
  const DecodeStatus st = decode(f, node_, false, m);
  if (st == DecodeStatus::kWrongId) return std::nullopt;  // other traffic: not counted
  canopen::count(stats_, st);
  auto abort_with = [&](std::uint32_t code) {
    result_ = Result{Status::kAborted, code, 0, 0};
    return encode(node_, true, Message{Kind::kAbort, index_, sub_, 0, code});
  };
  if (st == DecodeStatus::kOutOfRange) return abort_with(abort_code::kCommandSpecifier);
  if (st != DecodeStatus::kOk) return std::nullopt;
  if (m.kind == Kind::kAbort) {
    if (m.index == index_ && m.sub == sub_) result_ = Result{Status::kAborted, m.data, 0, 0};
    return std::nullopt;
  }
  if (m.index != index_ || m.sub != sub_) {  // stale answer to an earlier transfer
    ++stats_.out_of_range;
    --stats_.accepted;
    return std::nullopt;
  }
  if (pending_ == Kind::kUploadRequest && m.kind == Kind::kUploadResponse) {
    result_ = Result{Status::kDone, 0, m.data, m.size};
    return std::nullopt;
  }
  if (pending_ == Kind::kDownloadRequest && m.kind == Kind::kDownloadResponse) {
    result_ = Result{Status::kDone, 0, 0, 0};
    return std::nullopt;
  }
  return abort_with(abort_code::kCommandSpecifier);
}

std::optional<CanFrame> Client::poll(std::uint64_t now_ns) {
  if (!busy() || now_ns < deadline_ns_) return std::nullopt;
  result_ = Result{Status::kAborted, abort_code::kTimeout, 0, 0};
  return encode(node_, true, Message{Kind::kAbort, index_, sub_, 0, abort_code::kTimeout});
}

}  // namespace flexarm::hal::sdo
