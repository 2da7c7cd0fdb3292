// A minimal reader for the VTK XML image files in Data/ (one piece, the first point-data
// array, appended raw data, optionally zlib-compressed), so that the device check needs
// no VTK: it builds and runs with the core's own dependencies plus zlib.
#pragma once

#include "pbvr/Volume.h"

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace pbvr::test
{

struct VtiVolume
{
  std::vector<unsigned char> bytes; ///< the scalars, packed, x fastest
  VolumeDesc desc;                  ///< points into bytes
  std::string error;                ///< empty on success
};

namespace detail
{
inline std::string attribute(const std::string& s, size_t from, const char* name)
{
  const std::string key = std::string(" ") + name + "=\"";
  const size_t a = s.find(key, from);
  if (a == std::string::npos)
    return {};
  const size_t b = s.find('"', a + key.size());
  return s.substr(a + key.size(), b - a - key.size());
}
} // namespace detail

inline VtiVolume readVti(const std::string& path)
{
  VtiVolume v;
  std::ifstream f(path, std::ios::binary);
  if (!f)
  {
    v.error = "cannot open " + path;
    return v;
  }
  const std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t image = s.find("<ImageData");
  const size_t array = s.find("<DataArray", s.find("<PointData"));
  const size_t appended = s.find("<AppendedData");
  if (image == std::string::npos || array == std::string::npos || appended == std::string::npos ||
    detail::attribute(s, array, "format") != "appended")
  {
    v.error = path + ": not an ImageData file with appended point data";
    return v;
  }
  int e[6];
  std::istringstream(detail::attribute(s, image, "WholeExtent")) >> e[0] >> e[1] >> e[2] >> e[3] >> e[4] >> e[5];
  float sp[3] = { 1, 1, 1 };
  std::istringstream(detail::attribute(s, image, "Spacing")) >> sp[0] >> sp[1] >> sp[2];
  const std::string type = detail::attribute(s, array, "type");
  const bool header64 = detail::attribute(s, 0, "header_type") == "UInt64";
  const bool zlib = !detail::attribute(s, 0, "compressor").empty();
  const size_t offset = size_t(std::stoull(detail::attribute(s, array, "offset")));

  struct Type
  {
    const char* name;
    ScalarType type;
  };
  const Type types[] = { { "Int8", ScalarType::Int8 }, { "UInt8", ScalarType::UInt8 }, { "Int16", ScalarType::Int16 },
    { "UInt16", ScalarType::UInt16 }, { "Int32", ScalarType::Int32 }, { "UInt32", ScalarType::UInt32 },
    { "Float32", ScalarType::Float32 }, { "Float64", ScalarType::Float64 } };
  bool known = false;
  for (const Type& t : types)
    if (type == t.name)
    {
      v.desc.type = t.type;
      known = true;
    }
  if (!known)
  {
    v.error = path + ": unsupported array type " + type;
    return v;
  }
  v.desc.dims = glm::ivec3(e[1] - e[0] + 1, e[3] - e[2] + 1, e[5] - e[4] + 1);
  v.desc.spacing = glm::vec3(sp[0], sp[1], sp[2]);
  const size_t want = size_t(v.desc.voxelCount()) * size_t(scalarSize(v.desc.type));

  const size_t base = s.find('_', appended) + 1 + offset;
  const size_t hs = header64 ? 8 : 4;
  auto word = [&](size_t at) -> uint64_t {
    uint64_t w = 0;
    if (at + hs <= s.size())
      std::memcpy(&w, s.data() + at, hs); // little endian, as the files say
    return w;
  };
  if (!zlib)
  {
    if (word(base) != want || base + hs + want > s.size())
    {
      v.error = path + ": truncated data";
      return v;
    }
    v.bytes.assign(s.begin() + long(base + hs), s.begin() + long(base + hs + want));
  }
  else
  {
    const uint64_t blocks = word(base), blockSize = word(base + hs), last = word(base + 2 * hs);
    size_t at = base + (3 + blocks) * hs;
    v.bytes.resize(want);
    size_t out = 0;
    for (uint64_t b = 0; b < blocks; ++b)
    {
      const uint64_t cs = word(base + (3 + b) * hs);
      uLongf n = uLongf(b + 1 == blocks && last ? last : blockSize);
      if (out + n > want || at + cs > s.size() ||
        uncompress(v.bytes.data() + out, &n, reinterpret_cast<const Bytef*>(s.data() + at), uLong(cs)) != Z_OK)
      {
        v.error = path + ": corrupt zlib data";
        return v;
      }
      out += n;
      at += cs;
    }
    if (out != want)
    {
      v.error = path + ": size mismatch";
      return v;
    }
  }
  v.desc.data = v.bytes.data();
  return v;
}

} // namespace pbvr::test
