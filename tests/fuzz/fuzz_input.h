// Decodes a fuzzer's bytes into the arrays the binding hands the core: vertices, triangles and face
// ids, ragged polygon loops, rays and lights. Small grid values are favoured (degenerate geometry:
// shared vertices, collinear and coplanar points); raw doubles (NaN, inf, subnormals) stay possible.
// tests/fuzz/make_seeds.py writes the same encoding from the corpus scenes.
#pragma once
#include <cstdint>
#include <cstring>
#include <vector>

namespace appel_fuzz {

class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : p_(data), end_(data + size) {}
  uint8_t U8() { return p_ < end_ ? *p_++ : 0; }
  int32_t I32() {
    int32_t v = 0;
    Copy(&v, sizeof v);
    return v;
  }
  /// A coordinate: tag < 0xF0 gives a grid value (int8)/4; tag >= 0xF0 reads a raw little-endian double.
  double F64() {
    const uint8_t tag = U8();
    if (tag < 0xF0) return static_cast<int8_t>(U8()) / 4.0;
    double v = 0;
    Copy(&v, sizeof v);
    return v;
  }
  bool Done() const { return p_ >= end_; }

 private:
  void Copy(void* dst, size_t n) {
    const size_t k = static_cast<size_t>(end_ - p_) < n ? static_cast<size_t>(end_ - p_) : n;
    std::memset(dst, 0, n);
    std::memcpy(dst, p_, k);
    p_ += k;
  }
  const uint8_t* p_;
  const uint8_t* end_;
};

/// A triangle soup as the binding receives it (indices may be out of range; the core must say BadIndex).
struct TriangleArrays {
  std::vector<double> vertices;
  std::vector<int32_t> triangles, triFace;
  size_t nv = 0, nt = 0;
};

inline TriangleArrays ReadTriangles(ByteReader& r) {
  TriangleArrays m;
  m.nv = 3 + r.U8() % 14;
  m.nt = 1 + r.U8() % 16;
  m.vertices.resize(3 * m.nv);
  for (double& x : m.vertices) x = r.F64();
  m.triangles.resize(3 * m.nt);
  for (int32_t& i : m.triangles) {
    const uint8_t b = r.U8();
    i = b == 0xFF ? -1 : (b == 0xFE ? static_cast<int32_t>(m.nv) : static_cast<int32_t>(b % m.nv));
  }
  m.triFace.resize(m.nt);
  for (int32_t& f : m.triFace) f = r.U8() % 6;
  return m;
}

/// Polygon faces (one loop each) over shared vertices, as engine.Scene's ragged arrays.
struct PolygonArrays {
  std::vector<double> vertices, faceNormal;
  std::vector<int32_t> loopVerts;
  std::vector<int64_t> loopStart{0}, faceLoopStart{0};
  size_t nv = 0, nf = 0;
};

inline PolygonArrays ReadPolygons(ByteReader& r) {
  PolygonArrays m;
  m.nv = 3 + r.U8() % 14;
  m.vertices.resize(3 * m.nv);
  for (double& x : m.vertices) x = r.F64();
  m.nf = 1 + r.U8() % 6;
  for (size_t f = 0; f < m.nf; ++f) {
    const int n = 3 + r.U8() % 3;
    for (int k = 0; k < n; ++k) {
      const uint8_t b = r.U8();
      m.loopVerts.push_back(b == 0xFF ? -1 : static_cast<int32_t>(b % m.nv));
    }
    m.loopStart.push_back(static_cast<int64_t>(m.loopVerts.size()));
    m.faceLoopStart.push_back(static_cast<int64_t>(m.loopStart.size() - 1));
  }
  return m;
}

}  // namespace appel_fuzz
