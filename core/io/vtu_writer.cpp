#include "core/io/vtu_writer.hpp"

#include <cstdint>
#include <numeric>
#include <vector>

#include "core/io/atomic_file.hpp"

// Arrays are copied byte for byte from memory into a file that declares LittleEndian.
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "vtu_writer.cpp assumes a little-endian host"
#endif

namespace pec {

namespace {

constexpr char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

constexpr std::size_t base64_size(std::size_t bytes) { return (bytes + 2) / 3 * 4; }

// VTK reads an uncompressed inline array as one base64 stream holding the UInt64 byte count
// followed by the data, so both must be encoded together: padding may only appear at the very
// end. This encoder takes the stream in pieces and carries the 0-2 bytes left over between
// them, which avoids copying header and array into one buffer first.
class Base64Stream {
 public:
  explicit Base64Stream(std::string& out) : out_(out) {}

  void put(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    while (pending_ != 0 && n > 0) {
      buf_[pending_++] = *p++;
      --n;
      if (pending_ == 3) {
        const std::size_t pos = out_.size();
        out_.resize(pos + 4);
        encode3(buf_, &out_[pos]);
        pending_ = 0;
      }
    }
    const std::size_t groups = n / 3;
    if (groups > 0) {
      const std::size_t pos = out_.size();
      out_.resize(pos + 4 * groups);
      char* o = &out_[pos];
      for (std::size_t g = 0; g < groups; ++g, p += 3, o += 4) encode3(p, o);
      n -= 3 * groups;
    }
    while (n > 0) {
      buf_[pending_++] = *p++;
      --n;
    }
  }

  void finish() {
    if (pending_ == 0) return;
    if (pending_ == 1) buf_[1] = 0;
    buf_[2] = 0;
    char o[4];
    encode3(buf_, o);
    if (pending_ == 1) o[2] = '=';
    o[3] = '=';
    out_.append(o, 4);
    pending_ = 0;
  }

 private:
  static void encode3(const unsigned char* p, char* o) {
    const std::uint32_t v = (std::uint32_t{p[0]} << 16) | (std::uint32_t{p[1]} << 8) | p[2];
    o[0] = kBase64[v >> 18];
    o[1] = kBase64[(v >> 12) & 63];
    o[2] = kBase64[(v >> 6) & 63];
    o[3] = kBase64[v & 63];
  }

  std::string& out_;
  unsigned char buf_[3] = {0, 0, 0};
  int pending_ = 0;
};

const char* type_name(FieldView::Type t) {
  switch (t) {
    case FieldView::Type::Float64:
      return "Float64";
    case FieldView::Type::Int32:
      return "Int32";
    case FieldView::Type::Int64:
      return "Int64";
    case FieldView::Type::UInt8:
      return "UInt8";
  }
  return "Float64";
}

// Field names are identifiers today, but a quote or ampersand in one would otherwise produce
// a document ParaView refuses to parse.
void append_escaped(std::string& out, const std::string& s) {
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
}

// `extra` holds further attributes, each with a leading space.
void append_array(std::string& out, const char* indent, const char* type, const std::string& name,
                  int components, const void* data, std::size_t bytes, const char* extra = "") {
  out += indent;
  out += "<DataArray type=\"";
  out += type;
  out += "\" Name=\"";
  append_escaped(out, name);
  out += "\" NumberOfComponents=\"";
  out += std::to_string(components);
  out += '"';
  out += extra;
  out += " format=\"binary\">\n";
  out += indent;
  out += "  ";
  const std::uint64_t header = bytes;
  Base64Stream b64(out);
  b64.put(&header, sizeof header);
  if (bytes > 0) b64.put(data, bytes);
  b64.finish();
  out += '\n';
  out += indent;
  out += "</DataArray>\n";
}

}  // namespace

std::string vtu_document(const ParticleState& s, double time,
                         const std::vector<Vec3d>& phase_colors) {
  const std::size_t n = s.size();
  const std::vector<FieldView> fields = s.fields();

  // Reserving the whole document up front keeps a 1M-particle frame (~100 MB) from being
  // copied on every growth step.
  std::size_t payload = base64_size(8 + sizeof(double));
  std::size_t arrays = 7;  // TimeValue, Points, connectivity, offsets, types, speed, color
  payload += base64_size(8 + n * sizeof(Vec3d)) + 2 * base64_size(8 + n * 8) + base64_size(8 + n) +
             base64_size(8 + n * sizeof(double)) + base64_size(8 + n * sizeof(Vec3d));
  for (const FieldView& f : fields) {
    payload += base64_size(8 + f.bytes(n));
    ++arrays;
  }
  std::string out;
  out.reserve(payload + arrays * 160 + 1024);

  const std::string count = std::to_string(n);
  out +=
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n"
      "  <UnstructuredGrid>\n"
      "    <FieldData>\n";
  // ParaView takes the frame's time from this array when a series of files is loaded.
  append_array(out, "      ", "Float64", "TimeValue", 1, &time, sizeof time,
               " NumberOfTuples=\"1\"");
  out += "    </FieldData>\n    <Piece NumberOfPoints=\"";
  out += count;
  out += "\" NumberOfCells=\"";
  out += count;
  out += "\">\n      <PointData>\n";
  for (const FieldView& f : fields) {
    append_array(out, "        ", type_name(f.type), f.name, f.components, f.data, f.bytes(n));
  }
  {
    std::vector<double> speed(n);
    for (std::size_t i = 0; i < n; ++i) speed[i] = norm(s.v[i]);
    append_array(out, "        ", "Float64", "speed", 1, speed.data(), n * sizeof(double));
  }
  if (s.multiphase() && phase_colors.size() == static_cast<std::size_t>(s.n_phases)) {
    std::vector<Vec3d> color(n, Vec3d(0.6, 0.6, 0.6));
    for (std::size_t i = 0; i < n; ++i) {
      if (s.kind[i] != static_cast<std::uint8_t>(Kind::Fluid)) continue;
      color[i] = Vec3d();
      for (int k = 0; k < s.n_phases; ++k)
        color[i] += s.fraction[i * s.n_phases + k] * phase_colors[k];
    }
    append_array(out, "        ", "Float64", "color", 3, color.data(), n * sizeof(Vec3d));
  }
  out += "      </PointData>\n      <Points>\n";
  static_assert(sizeof(Vec3d) == 3 * sizeof(double), "Points are written straight from s.x");
  append_array(out, "        ", "Float64", "Points", 3, s.x.data(), n * sizeof(Vec3d));
  out += "      </Points>\n      <Cells>\n";
  {
    // One vertex cell per particle: connectivity 0..n-1, offsets 1..n. The offsets are the
    // connectivity shifted by one, so one buffer serves both.
    std::vector<std::int64_t> idx(n);
    std::iota(idx.begin(), idx.end(), std::int64_t{0});
    append_array(out, "        ", "Int64", "connectivity", 1, idx.data(), n * 8);
    for (std::int64_t& i : idx) ++i;
    append_array(out, "        ", "Int64", "offsets", 1, idx.data(), n * 8);
  }
  {
    constexpr std::uint8_t kVtkVertex = 1;
    const std::vector<std::uint8_t> types(n, kVtkVertex);
    append_array(out, "        ", "UInt8", "types", 1, types.data(), n);
  }
  out +=
      "      </Cells>\n"
      "    </Piece>\n"
      "  </UnstructuredGrid>\n"
      "</VTKFile>\n";
  return out;
}

void write_vtu(const std::filesystem::path& path, const ParticleState& s, double time,
               const std::vector<Vec3d>& phase_colors) {
  write_file_atomic(path, vtu_document(s, time, phase_colors));
}

}  // namespace pec
