// Regression tests for issue 12 (hostile input) in the I/O layer: printable one-line errors,
// capped reads of endless streams, regex-free .npy headers, checked shapes, checked JSON numbers.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <thread>
#include <cmath>
#include <filesystem>
#include <string>

#include "core/io/atomic_file.h"
#include "core/io/checked_math.h"
#include "core/io/error.h"
#include "core/io/input_file.h"
#include "core/io/json_file.h"
#include "core/io/limits.h"
#include "core/io/npy.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

// An error message: one line, printable ASCII or valid UTF-8, and not huge.
void ExpectOneClean(const std::string& msg) {
  EXPECT_FALSE(msg.empty());
  EXPECT_LT(msg.size(), 2600u) << msg.substr(0, 200);
  EXPECT_TRUE(IsValidUtf8(msg)) << Printable(msg);
  for (unsigned char c : msg) EXPECT_TRUE(c >= 0x20 && c != 0x7F) << "control byte " << int(c) << " in " << Printable(msg);
}

TEST(HostileIo, PrintableEscapesControlsAndBadUtf8AndKeepsGoodUtf8) {
  EXPECT_EQ(Printable("a\nb\tc\r\x01"), "a\\nb\\tc\\r\\x01");
  EXPECT_EQ(Printable("Schödl"), "Schödl");
  EXPECT_EQ(Printable("x\xff\xfey"), "x\\xFF\\xFEy");
  EXPECT_EQ(Printable("\xc3"), "\\xC3");              // truncated sequence
  EXPECT_EQ(Printable("\xed\xa0\x80"), "\\xED\\xA0\\x80");  // a UTF-16 surrogate is not UTF-8
  EXPECT_EQ(Printable(std::string(100, 'a'), 10), std::string(10, 'a') + "...");
  EXPECT_EQ(Quoted("it\n"), "'it\\n'");
  const Error e("bad\nfile\xff.csv", "line 2: cell '\x1b[31mred'");
  ExpectOneClean(e.what());
}

TEST(HostileIo, EndlessStreamsEndInAnErrorNotAHang) {
  const auto start = std::chrono::steady_clock::now();
  const std::string msg = ErrorOf([] { ReadFile("/dev/zero"); });
  EXPECT_NE(msg.find("/dev/zero"), std::string::npos) << msg;
  EXPECT_NE(msg.find("limit"), std::string::npos) << msg;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 20.0);
  // A small cap is honoured for streams too.
  EXPECT_NE(ErrorOf([] { ReadFile("/dev/zero", 1000); }).find("limit"), std::string::npos);
}

// Issue 25: a config on a FIFO whose writer came a moment later read as empty (the defaults).
TEST(HostileIo, AFifoIsReadFromItsWriterThatComesLater) {
  const auto d = FreshTestDir("hostile_fifo");
  const auto fifo = d / "c.toml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string text = "[similarity]\nwindow_m = 3\n";
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    FILE* f = std::fopen(fifo.c_str(), "w");  // blocks until the reader has it open
    if (f) {
      std::fputs(text.c_str(), f);
      std::fclose(f);
    }
  });
  const std::string got = ReadFile(fifo);
  writer.join();
  EXPECT_EQ(got, text);
}

TEST(HostileIo, RegularFilesAreCheckedBeforeReading) {
  const auto d = FreshTestDir("hostile_io");
  WriteFileAtomic(d / "big.txt", std::string(5000, 'x'));
  EXPECT_NE(ErrorOf([&] { ReadFile(d / "big.txt", 4096); }).find("more than"), std::string::npos);
  EXPECT_EQ(ReadFile(d / "big.txt", 5000).size(), 5000u);
  EXPECT_NE(ErrorOf([&] { ReadFile(d); }).find("is a folder"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadFile(d / "missing"); }).find("cannot read"), std::string::npos);
}

TEST(HostileIo, NpyHeaderPaddedWithSpacesIsRead) {
  // Regression: std::regex recursed once per character and overflowed the stack on a legal
  // header padded with ~30 KB of spaces (format 2.0 allows a 4 GiB header).
  const double v[2] = {1.5, -2.5};
  const std::string normal = EncodeNpy({2}, v, false);
  const size_t header_len = static_cast<unsigned char>(normal[8]) | (static_cast<unsigned char>(normal[9]) << 8);
  std::string dict = normal.substr(10, header_len);
  dict.pop_back();  // '\n'
  dict.append(30000, ' ');
  dict += '\n';
  std::string bytes = "\x93NUMPY";
  bytes += '\x02';
  bytes += '\x00';
  const uint32_t len = static_cast<uint32_t>(dict.size());
  for (int i = 0; i < 4; ++i) bytes += static_cast<char>((len >> (8 * i)) & 0xff);
  bytes += dict;
  bytes.append(normal.substr(10 + header_len));
  const NpyArray a = ParseNpy(bytes, "padded.npy");
  ASSERT_EQ(a.shape, (std::vector<int64_t>{2}));
  EXPECT_EQ(a.values, (std::vector<double>{1.5, -2.5}));
}

std::string NpyWithShape(const std::string& shape, size_t data_bytes) {
  std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': " + shape + ", }";
  dict.append((64 - (10 + dict.size() + 1) % 64) % 64, ' ');
  dict += '\n';
  std::string bytes = "\x93NUMPY\x01";
  bytes += '\x00';
  bytes += static_cast<char>(dict.size() & 0xff);
  bytes += static_cast<char>(dict.size() >> 8);
  return bytes + dict + std::string(data_bytes, '\0');
}

TEST(HostileIo, NpyShapesAreCheckedNotMisread) {
  // Regression: "(-30, 30)" was read as 30 x 30 (the regex took the digits only).
  std::string msg = ErrorOf([] { ParseNpy(NpyWithShape("(-30, 30)", 900 * 8), "neg.npy"); });
  EXPECT_NE(msg.find("negative"), std::string::npos) << msg;
  // Regression: 20-digit dimensions were std::out_of_range (an internal error, exit 3).
  msg = ErrorOf([] { ParseNpy(NpyWithShape("(99999999999999999999, 1)", 8), "digits.npy"); });
  EXPECT_NE(msg.find("digits.npy"), std::string::npos) << msg;
  // Regression: the product of dimensions overflowed int64 and could match a small file.
  msg = ErrorOf([] { ParseNpy(NpyWithShape("(4294967296, 4294967296)", 0), "overflow.npy"); });
  EXPECT_NE(msg.find("too many elements"), std::string::npos) << msg;
  msg = ErrorOf([] { ParseNpy(NpyWithShape("(2305843009213693952,)", 0), "big.npy"); });  // 2^61 x 8 bytes
  EXPECT_NE(msg.find("big.npy"), std::string::npos) << msg;
  // A shape larger than the data is refused before allocating.
  msg = ErrorOf([] { ParseNpy(NpyWithShape("(100000000, 100)", 16), "short.npy"); });
  EXPECT_NE(msg.find("data size does not match"), std::string::npos) << msg;
  // Garbage in the header is quoted, printable and short.
  std::string junk = NpyWithShape("(2, 2)", 32);
  junk[20] = '\n';
  junk[21] = '\x1b';
  ExpectOneClean(ErrorOf([&] { ParseNpy(junk, "junk.npy"); }));
  EXPECT_EQ(ParseNpy(NpyWithShape("(2, 2)", 32), "ok.npy").values.size(), 4u);
  EXPECT_EQ(ParseNpy(NpyWithShape("()", 8), "scalar.npy").values.size(), 1u);
  EXPECT_EQ(ParseNpy(NpyWithShape("(0, 5)", 0), "empty.npy").values.size(), 0u);
}

TEST(HostileIo, NpyFromAStreamIsCapped) {
  EXPECT_NE(ErrorOf([] { ReadNpy("/dev/zero"); }).find("not a .npy"), std::string::npos);
}

TEST(HostileIo, CheckedArithmetic) {
  EXPECT_FALSE(CheckedMul(int64_t{1} << 32, int64_t{1} << 31));
  EXPECT_EQ(*CheckedMul(int64_t{1} << 31, int64_t{1} << 31), int64_t{1} << 62);
  EXPECT_FALSE(CheckedAdd(INT64_MAX, 1));
  EXPECT_FALSE(ExactInteger(std::nan(""), 0, 10));
  EXPECT_FALSE(ExactInteger(1e300, 0, INT64_MAX));
  EXPECT_FALSE(ExactInteger(0x1p63, 0, INT64_MAX));
  EXPECT_FALSE(ExactInteger(2.5, 0, 10));
  EXPECT_EQ(*ExactInteger(7.0, 0, 10), 7);
  EXPECT_EQ(*SaturatingCeil(1e300, 0, kMaxFrames), kMaxFrames);
  EXPECT_EQ(*SaturatingFloor(-1e300, 0, kMaxFrames), 0);
  EXPECT_FALSE(SaturatingCeil(std::nan(""), 0, 1));
}

TEST(HostileIo, JsonNumbersAreCheckedAndDumpsSurviveBadUtf8) {
  const nlohmann::json j = nlohmann::json::parse(R"({"a": 1e300, "b": -1, "c": 12, "d": 3.0, "e": 18446744073709551615})");
  EXPECT_NE(ErrorOf([&] { JsonInteger(j, "a", 0, kMaxFrames, "f.json", ""); }).find("\"a\" must be an integer"),
            std::string::npos);
  EXPECT_THROW(JsonInteger(j, "b", 0, 10, "f.json", ""), Error);
  EXPECT_THROW(JsonInteger(j, "e", 0, INT64_MAX, "f.json", ""), Error);
  EXPECT_EQ(JsonInteger(j, "c", 0, 100, "f.json", ""), 12);
  EXPECT_EQ(JsonInteger(j, "d", 0, 100, "f.json", ""), 3);
  EXPECT_THROW(JsonNumber(j, "a", 0, 1e6, "f.json", ""), Error);
  // Regression: nlohmann's dump threw type_error.316 (an internal error) on a non-UTF-8 name.
  const nlohmann::json named = {{"name", std::string("clip\xff\xfe")}};
  EXPECT_THROW(named.dump(), nlohmann::json::type_error);
  EXPECT_TRUE(IsValidUtf8(DumpJson(named)));
  EXPECT_NE(ErrorOf([] { ParseJsonText("{\"a\":\n\x01", "bad.json"); }).find("bad.json: not valid JSON"), std::string::npos);
}

}  // namespace
}  // namespace sbmpd
