// SDO expedited client/server: golden frames (CiA 301 7.2.4.3.3/.6/.17) and abort paths.
#include <gtest/gtest.h>

#include <initializer_list>

#include "golden_frame.hpp"
#include "flexarm/canopen_slave/object_dictionary.hpp"
#include "flexarm/canopen_slave/sdo_server.hpp"
#include "flexarm/hal/sdo.hpp"

namespace co = flexarm::hal::canopen;
namespace sdo = flexarm::hal::sdo;
namespace od = flexarm::slave::od;
using flexarm::hal::CanFrame;

namespace {
using flexarm::test::frame;

struct DriveServer : ::testing::Test {
  od::Dictionary dict{od::drive_entries(), 2};
  flexarm::slave::SdoServer server{dict};
  std::optional<CanFrame> ask(std::initializer_list<int> bytes) { return server.handle(frame(0x602, bytes)); }
};
}  // namespace

TEST(SdoCodec, Golden) {
  // Upload request 0x6041:00 to node 2: 40 41 60 00 00 00 00 00 on 0x602.
  EXPECT_EQ(sdo::encode(2, true, {sdo::Kind::kUploadRequest, 0x6041, 0, 0, 0}),
            frame(0x602, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}));
  // Download 0x6060:00 = 10 (1 byte): 2F 60 60 00 0A 00 00 00.
  EXPECT_EQ(sdo::encode(2, true, {sdo::Kind::kDownloadRequest, 0x6060, 0, 1, 10}),
            frame(0x602, {0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}));
  // Download 0x1017:00 = 100 (2 bytes): 2B 17 10 00 64 00 00 00.
  EXPECT_EQ(sdo::encode(1, true, {sdo::Kind::kDownloadRequest, 0x1017, 0, 2, 100}),
            frame(0x601, {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}));
  // 4-byte download: 23, upload response 4 bytes: 43, download response: 60.
  EXPECT_EQ(sdo::encode(1, true, {sdo::Kind::kDownloadRequest, 0x1016, 1, 4, 0x007F00FA}),
            frame(0x601, {0x23, 0x16, 0x10, 0x01, 0xFA, 0x00, 0x7F, 0x00}));
  EXPECT_EQ(sdo::encode(1, false, {sdo::Kind::kUploadResponse, 0x6076, 0, 4, 100}),
            frame(0x581, {0x43, 0x76, 0x60, 0x00, 0x64, 0, 0, 0}));
  EXPECT_EQ(sdo::encode(1, false, {sdo::Kind::kDownloadResponse, 0x6060, 0, 0, 0}),
            frame(0x581, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  // Abort 0x06020000 on 0x2345:07: 80 45 23 07 00 00 02 06.
  EXPECT_EQ(sdo::encode(1, false, {sdo::Kind::kAbort, 0x2345, 7, 0, 0x06020000}),
            frame(0x581, {0x80, 0x45, 0x23, 0x07, 0x00, 0x00, 0x02, 0x06}));
}

TEST(SdoCodec, RoundTripAndRejects) {
  for (std::uint8_t size = 0; size <= 4; ++size) {
    const sdo::Message m{sdo::Kind::kDownloadRequest, 0x6071, 0, size,
                         size == 0 || size == 4 ? 0xDEADBEEF : 0x5A & 0xFF};
    sdo::Message d{};
    ASSERT_EQ(sdo::decode(sdo::encode(3, true, m), 3, true, d), co::DecodeStatus::kOk);
    EXPECT_EQ(d, m);
  }
  sdo::Message d{};
  EXPECT_EQ(sdo::decode(frame(0x603, {0x40, 0x41, 0x60, 0x00}), 3, true, d), co::DecodeStatus::kWrongLen);
  EXPECT_EQ(sdo::decode(frame(0x603, {0x21, 0x41, 0x60, 0, 4, 0, 0, 0}), 3, true, d),
            co::DecodeStatus::kOutOfRange);  // segmented download initiate
  EXPECT_EQ(sdo::decode(frame(0x603, {0xC0, 0x41, 0x60, 0, 0, 0, 0, 0}), 3, true, d),
            co::DecodeStatus::kOutOfRange);  // block download
  EXPECT_EQ(sdo::decode(frame(0x583, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0}), 3, true, d), co::DecodeStatus::kWrongId);
}

TEST_F(DriveServer, ExpeditedUpload) {
  auto r = ask({0x40, 0x76, 0x60, 0x00, 0, 0, 0, 0});  // 0x6076 rated torque
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x43, 0x76, 0x60, 0x00, 0x0A, 0x00, 0x00, 0x00}));  // 10 mNm
  r = ask({0x40, 0x00, 0x18, 0x01, 0, 0, 0, 0});  // 0x1800:01 TPDO1 COB-ID = 0x40000182 (bit 30: no RTR)
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x43, 0x00, 0x18, 0x01, 0x82, 0x01, 0x00, 0x40}));
  r = ask({0x40, 0x00, 0x1A, 0x02, 0, 0, 0, 0});  // 0x1A00:02 = 0x20100010
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x43, 0x00, 0x1A, 0x02, 0x10, 0x00, 0x10, 0x20}));
  r = ask({0x40, 0x60, 0x60, 0x00, 0, 0, 0, 0});  // 0x6060 INT8 = 10: 1 byte, 4F
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x4F, 0x60, 0x60, 0x00, 0x0A, 0x00, 0x00, 0x00}));
  r = ask({0x40, 0x17, 0x10, 0x00, 0, 0, 0, 0});  // 0x1017 UINT16 = 100: 2 bytes, 4B
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x4B, 0x17, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00}));
  r = ask({0x40, 0x8F, 0x60, 0x01, 0, 0, 0, 0});  // 0x608F:01 = 2^20 = 0x00100000 increments
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x43, 0x8F, 0x60, 0x01, 0x00, 0x00, 0x10, 0x00}));
  r = ask({0x40, 0x8F, 0x60, 0x02, 0, 0, 0, 0});  // 0x608F:02 = 1 revolution
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x43, 0x8F, 0x60, 0x02, 0x01, 0x00, 0x00, 0x00}));
  r = ask({0x40, 0x11, 0x20, 0x00, 0, 0, 0, 0});  // 0x2011 UINT16 = 16 counts/s per LSB
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x4B, 0x11, 0x20, 0x00, 0x10, 0x00, 0x00, 0x00}));
}

TEST_F(DriveServer, ExpeditedDownload) {
  auto r = ask({0x2B, 0x17, 0x10, 0x00, 0x32, 0x00, 0, 0});  // 0x1017 = 50 ms
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, frame(0x582, {0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(dict.get(0x1017, 0), 50);
  r = ask({0x2B, 0x71, 0x60, 0x00, 0x18, 0xFC, 0, 0});  // 0x6071 = -1000
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->data[0], 0x60);
  EXPECT_EQ(dict.get(0x6071, 0), -1000);
}

TEST_F(DriveServer, AbortPaths) {
  struct Case {
    std::initializer_list<int> req;
    std::uint32_t code;
  };
  const Case cases[] = {
      {{0x40, 0x45, 0x23, 0x00, 0, 0, 0, 0}, 0x06020000},        // no object
      {{0x40, 0x00, 0x18, 0x04, 0, 0, 0, 0}, 0x06090011},        // no sub-index
      {{0x2B, 0x41, 0x60, 0x00, 0, 0, 0, 0}, 0x06010002},        // statusword is ro
      {{0x23, 0x76, 0x60, 0x00, 1, 0, 0, 0}, 0x06010002},        // rated torque const
      {{0x2B, 0x00, 0x1A, 0x01, 0, 0, 0, 0}, 0x06010002},        // fixed mapping
      {{0x23, 0x17, 0x10, 0x00, 1, 0, 0, 0}, 0x06070012},        // 4 bytes into UINT16
      {{0x2F, 0x17, 0x10, 0x00, 1, 0, 0, 0}, 0x06070013},        // 1 byte into UINT16
      {{0x2F, 0x60, 0x60, 0x00, 0x08, 0, 0, 0}, 0x06090030},     // mode 8 unsupported
      {{0x2B, 0x5A, 0x60, 0x00, 0x09, 0, 0, 0}, 0x06090031},     // quick stop option 9
      {{0x2B, 0x71, 0x60, 0x00, 0x00, 0x80, 0, 0}, 0x06090032},  // torque -32768
      {{0x21, 0x17, 0x10, 0x00, 2, 0, 0, 0}, 0x05040001},        // segmented initiate
      {{0xA0, 0x17, 0x10, 0x00, 0, 0, 0, 0}, 0x05040001},        // block upload
      {{0xE0, 0x17, 0x10, 0x00, 0, 0, 0, 0}, 0x05040001},        // reserved cs 7
  };
  for (const auto& c : cases) {
    const auto r = ask(c.req);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->id, 0x582u);
    EXPECT_EQ(r->data[0], 0x80);
    const std::uint32_t code = static_cast<std::uint32_t>(r->data[4]) | (r->data[5] << 8) | (r->data[6] << 16) |
                               (static_cast<std::uint32_t>(r->data[7]) << 24);
    EXPECT_EQ(code, c.code) << std::hex << "byte0 " << int(*c.req.begin());
    EXPECT_EQ(r->data[1], *(c.req.begin() + 1));  // multiplexer echoed
    EXPECT_EQ(r->data[2], *(c.req.begin() + 2));
    EXPECT_EQ(r->data[3], *(c.req.begin() + 3));
  }
  EXPECT_EQ(dict.get(0x1017, 0), 100);  // nothing written by the failed requests
}

TEST_F(DriveServer, IgnoresMalformedAndForeign) {
  EXPECT_FALSE(ask({0x40, 0x41, 0x60}).has_value());  // DLC 3
  EXPECT_FALSE(server.handle(frame(0x603, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0})).has_value());
  EXPECT_FALSE(ask({0x80, 0x41, 0x60, 0, 0, 0, 0, 0}).has_value());  // client abort
  EXPECT_EQ(server.stats().wrong_len, 1u);
  EXPECT_EQ(server.stats().wrong_id, 1u);
}

TEST(SdoClient, UploadDownloadAgainstServer) {
  od::Dictionary dict{od::gauge_entries(), 4};
  flexarm::slave::SdoServer server{dict};
  sdo::Client client{};
  auto req = client.upload(4, 0x1A00, 1, 0);
  ASSERT_TRUE(req.has_value());
  EXPECT_FALSE(client.upload(4, 0x1A00, 1, 0).has_value());  // one at a time
  auto resp = server.handle(*req);
  ASSERT_TRUE(resp.has_value());
  EXPECT_FALSE(client.on_frame(*resp).has_value());
  ASSERT_EQ(client.result().status, sdo::Client::Status::kDone);
  EXPECT_EQ(client.result().data, 0x21000020u);
  EXPECT_EQ(client.result().size, 4);

  req = client.download(4, 0x1017, 0, 20, 2, 0);
  ASSERT_TRUE(req.has_value());
  client.on_frame(*server.handle(*req));
  EXPECT_EQ(client.result().status, sdo::Client::Status::kDone);
  EXPECT_EQ(dict.get(0x1017, 0), 20);

  req = client.download(4, 0x2100, 0, 20, 4, 0);  // read-only
  client.on_frame(*server.handle(*req));
  EXPECT_EQ(client.result().status, sdo::Client::Status::kAborted);
  EXPECT_EQ(client.result().abort_code, sdo::abort_code::kReadOnly);
}

TEST(SdoClient, TimeoutOnInjectedTime) {
  sdo::Client client{50'000'000};
  ASSERT_TRUE(client.upload(2, 0x6041, 0, 1'000'000).has_value());
  EXPECT_FALSE(client.poll(50'999'999).has_value());
  auto ab = client.poll(51'000'000);
  ASSERT_TRUE(ab.has_value());
  EXPECT_EQ(*ab, frame(0x602, {0x80, 0x41, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05}));
  EXPECT_EQ(client.result().status, sdo::Client::Status::kAborted);
  EXPECT_EQ(client.result().abort_code, 0x05040000u);
  EXPECT_FALSE(client.poll(60'000'000).has_value());  // reported once
}

TEST(SdoClient, UnexpectedAndStaleResponses) {
  sdo::Client client{};
  ASSERT_TRUE(client.upload(2, 0x6041, 0, 0).has_value());
  // Answer for a different object: ignored (stale), transfer still running.
  EXPECT_FALSE(client.on_frame(frame(0x582, {0x4B, 0x64, 0x60, 0, 1, 0, 0, 0})).has_value());
  EXPECT_TRUE(client.busy());
  // A download response to an upload: client aborts with 0x05040001.
  auto ab = client.on_frame(frame(0x582, {0x60, 0x41, 0x60, 0, 0, 0, 0, 0}));
  ASSERT_TRUE(ab.has_value());
  EXPECT_EQ(*ab, frame(0x602, {0x80, 0x41, 0x60, 0x00, 0x01, 0x00, 0x04, 0x05}));
  // A segmented upload response: also aborted.
  ASSERT_TRUE(client.upload(2, 0x6041, 0, 0).has_value());
  ab = client.on_frame(frame(0x582, {0x41, 0x41, 0x60, 0, 9, 0, 0, 0}));
  ASSERT_TRUE(ab.has_value());
  EXPECT_EQ(client.result().abort_code, sdo::abort_code::kCommandSpecifier);
  // Server abort ends the transfer with its code.
  ASSERT_TRUE(client.upload(2, 0x6041, 0, 0).has_value());
  client.on_frame(frame(0x582, {0x80, 0x41, 0x60, 0, 0x00, 0x00, 0x02, 0x06}));
  EXPECT_EQ(client.result().status, sdo::Client::Status::kAborted);
  EXPECT_EQ(client.result().abort_code, 0x06020000u);
}
