#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/io/atomic_file.hpp"
#include "core/io/vtu_writer.hpp"
#include "core/memory_estimate.hpp"
#include "core/state.hpp"

namespace fs = std::filesystem;

namespace {

// Independent of the writer's encoder on purpose: a shared bug would otherwise cancel out.
std::string base64_decode(const std::string& in) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  if (in.size() % 4 != 0) throw std::runtime_error("base64 length not a multiple of 4");
  std::string out;
  for (std::size_t i = 0; i < in.size(); i += 4) {
    int v[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = in[i + k];
      if (c == '=') {
        // Padding is only legal in the last group, in its last two places.
        if (i + 4 != in.size() || k < 2) throw std::runtime_error("misplaced base64 padding");
        v[k] = 0;
        ++pad;
      } else {
        if (pad > 0) throw std::runtime_error("data after base64 padding");
        v[k] = value(c);
        if (v[k] < 0) throw std::runtime_error("invalid base64 character");
      }
    }
    const std::uint32_t w = (std::uint32_t(v[0]) << 18) | (std::uint32_t(v[1]) << 12) |
                            (std::uint32_t(v[2]) << 6) | std::uint32_t(v[3]);
    out += static_cast<char>((w >> 16) & 0xFF);
    if (pad < 2) out += static_cast<char>((w >> 8) & 0xFF);
    if (pad < 1) out += static_cast<char>(w & 0xFF);
  }
  return out;
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// The opening tag and the base64 text (whitespace stripped) of the DataArray with this Name.
struct RawArray {
  bool found = false;
  std::string open_tag;
  std::string text;
};

RawArray find_array(const std::string& doc, const std::string& name) {
  RawArray r;
  const std::string key = "Name=\"" + name + "\"";
  const std::size_t at = doc.find(key);
  if (at == std::string::npos) return r;
  const std::size_t open = doc.rfind("<DataArray", at);
  const std::size_t gt = doc.find('>', at);
  const std::size_t close = doc.find("</DataArray>", gt);
  if (open == std::string::npos || gt == std::string::npos || close == std::string::npos) return r;
  r.found = true;
  r.open_tag = doc.substr(open, gt + 1 - open);
  for (std::size_t i = gt + 1; i < close; ++i) {
    if (doc[i] != ' ' && doc[i] != '\n' && doc[i] != '\t' && doc[i] != '\r') r.text += doc[i];
  }
  return r;
}

// Decodes an inline binary array and checks its UInt64 header against the payload size.
template <typename T>
std::vector<T> decode_array(const std::string& doc, const std::string& name) {
  const RawArray raw = find_array(doc, name);
  EXPECT_TRUE(raw.found) << name;
  if (!raw.found) return {};
  const std::string bytes = base64_decode(raw.text);
  EXPECT_GE(bytes.size(), 8u) << name;
  if (bytes.size() < 8) return {};
  std::uint64_t header = 0;
  std::memcpy(&header, bytes.data(), 8);
  EXPECT_EQ(header, bytes.size() - 8) << name;
  EXPECT_EQ((bytes.size() - 8) % sizeof(T), 0u) << name;
  std::vector<T> values((bytes.size() - 8) / sizeof(T));
  if (!values.empty()) std::memcpy(values.data(), bytes.data() + 8, values.size() * sizeof(T));
  return values;
}

std::string attribute(const std::string& tag, const std::string& attr) {
  const std::string key = " " + attr + "=\"";
  const std::size_t at = tag.find(key);
  if (at == std::string::npos) return "<missing>";
  const std::size_t begin = at + key.size();
  return tag.substr(begin, tag.find('"', begin) - begin);
}

std::size_t count_of(const std::string& doc, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t at = doc.find(needle); at != std::string::npos; at = doc.find(needle, at + 1))
    ++n;
  return n;
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("pec_test_io_" + std::to_string(::getpid()) + "_" +
                                        info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

pec::ParticleState three_particles() {
  pec::ParticleState s;
  s.push_back({0.1, 0.2, 0.3}, {3.0, 4.0, 0.0}, 1.5, 0.001, pec::Kind::Fluid, 0);
  s.push_back({-1.0, 2.5, 1e-9}, {0.0, 0.0, -2.0}, 2.5, 0.002, pec::Kind::Fluid, 1);
  s.push_back({7.0, -0.0, 1e300}, {1.0, 2.0, 2.0}, 0.5, 0.003, pec::Kind::Boundary, 2);
  s.pressure = {101325.0, -12.5, 0.1 + 0.2};
  s.density = {1.0, 0.99, 1.0 / 3.0};
  s.neighbor_count = {30, 31, -1};
  s.kappa = {1e-300, 0.0, 42.0};
  return s;
}

// ----------------------------------------------------------------------------- atomic file

using AtomicFile = TempDir;

TEST_F(AtomicFile, WritesContentExactlyAndLeavesNoTemp) {
  const fs::path p = dir_ / "frame.vtu";
  std::string contents = "header\n";
  contents += std::string("\0\xff\x01 binary", 10);
  for (int i = 0; i < 300000; ++i) contents += static_cast<char>(i * 7);  // > one page
  pec::write_file_atomic(p, contents);
  EXPECT_EQ(read_file(p), contents);
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
}

TEST_F(AtomicFile, ReplacesExistingFileAndWritesEmpty) {
  const fs::path p = dir_ / "stats.csv";
  pec::write_file_atomic(p, "a much longer first version\n");
  pec::write_file_atomic(p, "short\n");
  EXPECT_EQ(read_file(p), "short\n");
  pec::write_file_atomic(p, "");
  EXPECT_TRUE(fs::exists(p));
  EXPECT_EQ(fs::file_size(p), 0u);
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
}

TEST_F(AtomicFile, MissingDirectoryThrowsIoErrorNamingThePath) {
  const fs::path p = dir_ / "missing" / "frame.vtu";
  try {
    pec::write_file_atomic(p, "x");
    FAIL() << "expected IoError";
  } catch (const pec::IoError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(std::strerror(ENOENT)), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(dir_ / "missing"));  // the directory is not created
}

TEST_F(AtomicFile, FailedRenameRemovesTemp) {
  // A non-empty directory under the target name lets open/write/fsync succeed and the
  // rename fail, which exercises the cleanup after the temp file exists.
  const fs::path p = dir_ / "frame.vtu";
  fs::create_directories(p / "occupied");
  EXPECT_THROW(pec::write_file_atomic(p, "data"), pec::IoError);
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  EXPECT_TRUE(fs::is_directory(p / "occupied"));
}

// ----------------------------------------------------------------------------- base64

TEST(Base64, TestDecoderMatchesRfc4648Vectors) {
  EXPECT_EQ(base64_decode(""), "");
  EXPECT_EQ(base64_decode("Zg=="), "f");
  EXPECT_EQ(base64_decode("Zm8="), "fo");
  EXPECT_EQ(base64_decode("Zm9v"), "foo");
  EXPECT_EQ(base64_decode("Zm9vYg=="), "foob");
  EXPECT_EQ(base64_decode("Zm9vYmE="), "fooba");
  EXPECT_EQ(base64_decode("Zm9vYmFy"), "foobar");
  EXPECT_EQ(base64_decode("+/8A"), std::string("\xfb\xff\x00", 3));
  EXPECT_THROW(base64_decode("Zm9"), std::runtime_error);
  EXPECT_THROW(base64_decode("Z=9v"), std::runtime_error);
}

// Known encodings (header + payload, computed independently) covering all three padding cases.
TEST(Base64, WriterEncodesKnownVectors) {
  pec::ParticleState empty;
  const std::string doc0 = pec::vtu_document(empty, 0.5);
  EXPECT_EQ(find_array(doc0, "TimeValue").text, "CAAAAAAAAAAAAAAAAADgPw==");  // 16 bytes
  EXPECT_EQ(find_array(doc0, "Points").text, "AAAAAAAAAAA=");                 // 8 bytes

  pec::ParticleState one;
  one.push_back({0, 0, 0}, {0, 0, 0}, 1.0, 1.0, pec::Kind::Boundary, 0);
  EXPECT_EQ(find_array(pec::vtu_document(one, 0.0), "kind").text, "AQAAAAAAAAAB");  // 9 bytes

  EXPECT_EQ(find_array(pec::vtu_document(three_particles(), 0.0), "types").text,
            "AwAAAAAAAAABAQE=");  // 11 bytes
}

TEST(Base64, EveryFieldRoundTripsByteForByte) {
  const pec::ParticleState s = three_particles();
  const std::string doc = pec::vtu_document(s, 1.25);
  for (const pec::FieldView& f : s.fields()) {
    std::size_t elem = 8;
    if (f.type == pec::FieldView::Type::Int32) elem = 4;
    if (f.type == pec::FieldView::Type::UInt8) elem = 1;
    const std::size_t bytes = elem * static_cast<std::size_t>(f.components) * s.size();
    const std::vector<unsigned char> got = decode_array<unsigned char>(doc, f.name);
    ASSERT_EQ(got.size(), bytes) << f.name;
    EXPECT_EQ(std::memcmp(got.data(), f.data, bytes), 0) << f.name;
  }
}

// ----------------------------------------------------------------------------- vtu

TEST(Vtu, ThreeParticleDocument) {
  const pec::ParticleState s = three_particles();
  const std::string doc = pec::vtu_document(s, 0.125);

  EXPECT_EQ(doc.rfind("<?xml", 0), 0u);
  EXPECT_NE(doc.find("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
                     "byte_order=\"LittleEndian\" header_type=\"UInt64\">"),
            std::string::npos);
  EXPECT_NE(doc.find("<Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">"), std::string::npos);
  EXPECT_EQ(count_of(doc, "<Piece "), 1u);
  EXPECT_EQ(count_of(doc, "<DataArray "), count_of(doc, "</DataArray>"));
  EXPECT_NE(doc.find("</VTKFile>"), std::string::npos);

  for (const pec::FieldView& f : s.fields()) {
    const RawArray a = find_array(doc, f.name);
    ASSERT_TRUE(a.found) << f.name;
    EXPECT_EQ(count_of(doc, "Name=\"" + f.name + "\""), 1u) << f.name;
    EXPECT_EQ(attribute(a.open_tag, "NumberOfComponents"), std::to_string(f.components));
    EXPECT_EQ(attribute(a.open_tag, "format"), "binary");
  }
  EXPECT_EQ(attribute(find_array(doc, "velocity").open_tag, "type"), "Float64");
  EXPECT_EQ(attribute(find_array(doc, "kind").open_tag, "type"), "UInt8");
  EXPECT_EQ(attribute(find_array(doc, "material").open_tag, "type"), "Int32");
  EXPECT_EQ(attribute(find_array(doc, "id").open_tag, "type"), "Int64");
  EXPECT_EQ(attribute(find_array(doc, "speed").open_tag, "type"), "Float64");

  const std::vector<double> points = decode_array<double>(doc, "Points");
  ASSERT_EQ(points.size(), 9u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(points[3 * i + 0], s.x[i].x);
    EXPECT_EQ(points[3 * i + 1], s.x[i].y);
    EXPECT_EQ(points[3 * i + 2], s.x[i].z);
  }
  EXPECT_TRUE(std::signbit(points[7]));  // -0.0 survives: the bytes are copied, not printed
  EXPECT_EQ(attribute(find_array(doc, "Points").open_tag, "NumberOfComponents"), "3");

  const std::vector<double> pressure = decode_array<double>(doc, "pressure");
  EXPECT_EQ(pressure, (std::vector<double>{101325.0, -12.5, 0.1 + 0.2}));

  EXPECT_EQ(decode_array<double>(doc, "speed"), (std::vector<double>{5.0, 2.0, 3.0}));
  EXPECT_EQ(decode_array<std::int32_t>(doc, "neighbor_count"),
            (std::vector<std::int32_t>{30, 31, -1}));
  EXPECT_EQ(decode_array<std::uint8_t>(doc, "kind"), (std::vector<std::uint8_t>{0, 0, 1}));
  EXPECT_EQ(decode_array<std::int64_t>(doc, "id"), (std::vector<std::int64_t>{0, 1, 2}));

  EXPECT_EQ(decode_array<std::int64_t>(doc, "connectivity"), (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(decode_array<std::int64_t>(doc, "offsets"), (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_EQ(decode_array<std::uint8_t>(doc, "types"), (std::vector<std::uint8_t>{1, 1, 1}));
  EXPECT_EQ(attribute(find_array(doc, "connectivity").open_tag, "type"), "Int64");
  EXPECT_EQ(attribute(find_array(doc, "types").open_tag, "type"), "UInt8");

  const RawArray t = find_array(doc, "TimeValue");
  EXPECT_EQ(attribute(t.open_tag, "NumberOfTuples"), "1");
  EXPECT_EQ(decode_array<double>(doc, "TimeValue"), (std::vector<double>{0.125}));
  // FieldData belongs to the grid, not to the piece.
  EXPECT_LT(doc.find("</FieldData>"), doc.find("<Piece"));
}

TEST(Vtu, EmptyStateIsAValidDocument) {
  const pec::ParticleState s;
  const std::string doc = pec::vtu_document(s, 2.0);
  EXPECT_NE(doc.find("<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\">"), std::string::npos);
  for (const pec::FieldView& f : s.fields()) {
    EXPECT_TRUE(decode_array<unsigned char>(doc, f.name).empty()) << f.name;
  }
  for (const char* name : {"speed", "Points", "connectivity", "offsets", "types"}) {
    EXPECT_TRUE(decode_array<unsigned char>(doc, name).empty()) << name;
  }
  EXPECT_EQ(decode_array<double>(doc, "TimeValue"), (std::vector<double>{2.0}));
  EXPECT_NE(doc.find("</VTKFile>"), std::string::npos);
}

using VtuFile = TempDir;

TEST_F(VtuFile, WriteVtuWritesTheDocument) {
  const pec::ParticleState s = three_particles();
  const fs::path p = dir_ / "frame_0001.vtu";
  pec::write_vtu(p, s, 0.5);
  EXPECT_EQ(read_file(p), pec::vtu_document(s, 0.5));
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  EXPECT_THROW(pec::write_vtu(dir_ / "nope" / "frame.vtu", s, 0.5), pec::IoError);
}

}  // namespace

// `pec check`'s memory estimate: the host state counted exactly, the backends by their
// arrays; float below double, bonds counted.
TEST(MemoryEstimate, HostStateIsExactAndBondsCount) {
  pec::ParticleState s;
  for (int i = 0; i < 2; ++i)
    s.push_back(pec::Vec3d(i, 0, 0), pec::Vec3d(), 1.0, 1.0, pec::Kind::Fluid, 0);
  pec::Scene scene;
  scene.spacing = 0.1;
  scene.domain_min = pec::Vec3d(-1, -1, -1);
  scene.domain_max = pec::Vec3d(1, 1, 1);
  const pec::MemoryEstimate a = pec::estimate_memory(s, scene);
  // 4 vectors (96), 10 doubles (80), kind 1, material, neighbour count, handle 4 each, id 8
  EXPECT_EQ(a.host_state, 2 * (96 + 80 + 1 + 12 + 8));
  EXPECT_LT(a.cuda_float, a.cuda_double);
  EXPECT_GT(a.cpu_double, a.host_state);
  s.bonds.offset = {0, 1, 2};
  s.bonds.partner = {1, 0};
  s.bonds.reverse = {1, 0};
  s.bonds.rest_length = {1, 1};
  s.bonds.broken = {0, 0};
  s.bonds.plastic = {0, 0};
  s.bonds.weighted_volume = {1, 1};
  s.bonds.dilation_weight = {1, 1};
  s.bonds.shear_weight = {1, 1};
  const pec::MemoryEstimate b = pec::estimate_memory(s, scene);
  EXPECT_EQ(b.host_state - a.host_state, 3 * 8 + 2 * (8 + 8 + 8 + 1 + 8 + 8 + 8) + 2 * 8);
  EXPECT_GT(b.cuda_float, a.cuda_float + 2 * 17);
}
