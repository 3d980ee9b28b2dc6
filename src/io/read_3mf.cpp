// RotoMill stage "io": 3MF input (the format slicers and CAD export), through Debian's lib3mf.
// A 3MF file is a ZIP package whose model lists mesh objects, objects made of components (other
// objects, each with its transform) and build items (the objects to make, each with its
// transform). What gets made is the build: every build item's meshes, each vertex taken through
// the transforms from the mesh up to the build item, as one mesh (several shells are several
// components; the validation says what to do with them).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/text_parsing.h"

#include <Model/COM/NMR_DLLInterfaces.h>

#include <vector>

namespace rotomill::io_detail {

namespace {

// A lib3mf handle, released when it goes out of scope.
class Handle {
 public:
  Handle() = default;
  explicit Handle(NMR::PLib3MFBase* p) : p_(p) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (p_) NMR::lib3mf_release(p_);
  }
  NMR::PLib3MFBase** out() { return &p_; }
  [[nodiscard]] NMR::PLib3MFBase* get() const { return p_; }

 private:
  NMR::PLib3MFBase* p_ = nullptr;
};

// An affine map as 3MF gives it: rows of (rotation | translation), applied to column vectors.
struct Affine {
  Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();
  Vec3 shift = Vec3::Zero();
  [[nodiscard]] Vec3 operator()(const Vec3& p) const { return linear * p + shift; }
  // this after `inner`
  [[nodiscard]] Affine after(const Affine& inner) const { return {linear * inner.linear, linear * inner.shift + shift}; }
};

// 3MF stores the transform as the 4x3 matrix m of row vectors (p' = p m), lib3mf hands it over as
// its transpose: three rows of four (the last column the translation).
Affine affine_of(const NMR::MODELTRANSFORM& t) {
  Affine a;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a.linear(r, c) = t.m_fFields[r][c];
    a.shift[r] = t.m_fFields[r][3];
  }
  return a;
}

class Reader3mf {
 public:
  explicit Reader3mf(const std::string& name) : name_(name) {}

  // Throws InputError naming the file, with lib3mf's message, when a call fails.
  void check(LIB3MFRESULT result, NMR::PLib3MFBase* on, const char* what) const {
    if (result == 0) return;
    std::string message;
    DWORD code = 0;
    LPCSTR text = nullptr;
    if (on && NMR::lib3mf_getlasterror(on, &code, &text) == 0 && text) message = text;
    fail(name_, std::string("not a readable 3MF file (") + what + (message.empty() ? "" : ": " + message) + ")");
  }

  // The transform a component or build item may carry (lib3mf's has/get pair); the identity
  // when it has none.
  Affine optional_transform(NMR::PLib3MFBase* on, LIB3MFRESULT (*has_transform)(NMR::PLib3MFBase*, BOOL*),
                            LIB3MFRESULT (*get_transform)(NMR::PLib3MFBase*, NMR::MODELTRANSFORM*), const char* what) const {
    BOOL has = false;
    check(has_transform(on, &has), on, what);
    if (!has) return {};
    NMR::MODELTRANSFORM t;
    check(get_transform(on, &t), on, what);
    return affine_of(t);
  }

  void add_object(NMR::PLib3MFBase* object, const Affine& to_build, int depth, Mesh& mesh) {
    // The specification forbids cycles among components; a file may still have them.
    if (depth > 64) fail(name_, "3MF components nested deeper than 64 levels (a cycle?)");
    BOOL is_mesh = false, is_components = false;
    check(NMR::lib3mf_object_ismeshobject(object, &is_mesh), object, "object type");
    check(NMR::lib3mf_object_iscomponentsobject(object, &is_components), object, "object type");
    if (is_mesh) {
      DWORD vertices = 0, triangles = 0;
      check(NMR::lib3mf_meshobject_getvertexcount(object, &vertices), object, "vertex count");
      check(NMR::lib3mf_meshobject_gettrianglecount(object, &triangles), object, "triangle count");
      if (mesh.vertices.size() + vertices > INT_MAX || mesh.faces.size() + triangles > INT_MAX)
        fail(name_, "too many faces or vertices");
      const int base = static_cast<int>(mesh.vertices.size());
      for (DWORD v = 0; v < vertices; ++v) {
        NMR::MODELMESHVERTEX p;
        check(NMR::lib3mf_meshobject_getvertex(object, v, &p), object, "vertex");
        mesh.vertices.push_back(to_build(Vec3(p.m_fPosition[0], p.m_fPosition[1], p.m_fPosition[2])));
      }
      for (DWORD t = 0; t < triangles; ++t) {
        NMR::MODELMESHTRIANGLE tri;
        check(NMR::lib3mf_meshobject_gettriangle(object, t, &tri), object, "triangle");
        Face f;
        for (int k = 0; k < 3; ++k) {
          if (tri.m_nIndices[k] >= vertices)
            fail(name_, "3MF triangle " + std::to_string(t) + " refers to vertex " + std::to_string(tri.m_nIndices[k]) +
                            " of " + std::to_string(vertices));
          f[k] = base + static_cast<int>(tri.m_nIndices[k]);
        }
        mesh.faces.push_back(f);
      }
    } else if (is_components) {
      DWORD count = 0;
      check(NMR::lib3mf_componentsobject_getcomponentcount(object, &count), object, "component count");
      for (DWORD c = 0; c < count; ++c) {
        Handle component, inner;
        check(NMR::lib3mf_componentsobject_getcomponent(object, c, component.out()), object, "component");
        check(NMR::lib3mf_component_getobjectresource(component.get(), inner.out()), component.get(), "component object");
        const Affine local = optional_transform(component.get(), NMR::lib3mf_component_hastransform,
                                                NMR::lib3mf_component_gettransform, "component transform");
        add_object(inner.get(), to_build.after(local), depth + 1, mesh);
      }
    }
  }

  Mesh read(std::string_view data) {
    Handle model;
    check(NMR::lib3mf_createmodel(reinterpret_cast<NMR::PLib3MFModel**>(model.out())), nullptr, "model");
    Handle reader;
    check(NMR::lib3mf_model_queryreader(model.get(), "3mf", reader.out()), model.get(), "reader");
    std::vector<BYTE> bytes(data.begin(), data.end());
    check(NMR::lib3mf_reader_readfrombuffer(reader.get(), bytes.data(), bytes.size()), reader.get(), "package");
    Handle items;
    check(NMR::lib3mf_model_getbuilditems(model.get(), items.out()), model.get(), "build items");
    Mesh mesh;
    int count = 0;
    for (;;) {
      BOOL more = false;
      check(NMR::lib3mf_builditemiterator_movenext(items.get(), &more), items.get(), "build items");
      if (!more) break;
      Handle item, object;
      check(NMR::lib3mf_builditemiterator_getcurrent(items.get(), item.out()), items.get(), "build item");
      check(NMR::lib3mf_builditem_getobjectresource(item.get(), object.out()), item.get(), "build item object");
      const Affine placement = optional_transform(item.get(), NMR::lib3mf_builditem_hasobjecttransform,
                                                  NMR::lib3mf_builditem_getobjecttransform, "build item transform");
      add_object(object.get(), placement, 0, mesh);
      ++count;
    }
    if (count == 0) fail(name_, "3MF file with nothing to build (no build item)");
    return mesh;
  }

 private:
  const std::string& name_;
};

}  // namespace

Mesh parse_3mf(std::string_view data, const std::string& name) { return Reader3mf(name).read(data); }

}  // namespace rotomill::io_detail
