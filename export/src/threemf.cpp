// 3MF via lib3mf 1.8's C interface (NMR_DLLInterfaces.h): every returned object is released
// with lib3mf_release, every call's result checked.
#include "umbrella/io/threemf.hpp"

#include <cstdio>
#include <memory>

#include "Model/COM/NMR_DLLInterfaces.h"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

namespace umbrella::io {

namespace {

struct Release {
  void operator()(NMR::PLib3MFBase* p) const {
    if (p) NMR::lib3mf_release(p);
  }
};
using Handle = std::unique_ptr<NMR::PLib3MFBase, Release>;

// Throws IoError with lib3mf's own message when `result` is not success.
void check(LIB3MFRESULT result, NMR::PLib3MFBase* instance, const std::string& what) {
  if (result == LIB3MF_OK) return;
  DWORD code = 0;
  LPCSTR message = nullptr;
  std::string msg;
  if (instance && NMR::lib3mf_getlasterror(instance, &code, &message) == LIB3MF_OK && message) msg = message;
  char hex[32];
  std::snprintf(hex, sizeof hex, "0x%X", static_cast<unsigned>(result));
  throw IoError(str_cat("3MF: ", what, " failed (lib3mf error ", hex, msg.empty() ? "" : ": ", msg, ")"));
}

const char* unit_name(DWORD u) {
  switch (u) {
    case NMR::MODELUNIT_MICROMETER:
      return "micron";
    case NMR::MODELUNIT_MILLIMETER:
      return "millimeter";
    case NMR::MODELUNIT_CENTIMETER:
      return "centimeter";
    case NMR::MODELUNIT_INCH:
      return "inch";
    case NMR::MODELUNIT_FOOT:
      return "foot";
    case NMR::MODELUNIT_METER:
      return "meter";
    default:
      return "unknown";
  }
}

}  // namespace

void write_3mf(const std::string& path, const std::vector<NamedMesh>& objects) {
  UMBRELLA_REQUIRE(!objects.empty(), "3MF ", path, ": no objects to write");
  for (const auto& o : objects) {
    UMBRELLA_REQUIRE(!o.mesh.empty(), "3MF ", path, ": object ", o.name, " has an empty mesh");
    const int nv = static_cast<int>(o.mesh.vertices.size());
    for (const auto& f : o.mesh.faces)
      for (int k = 0; k < 3; ++k)
        UMBRELLA_REQUIRE(f[k] >= 0 && f[k] < nv, "3MF ", path, ": object ", o.name, ": vertex index ", f[k],
                         " out of range");
  }
  NMR::PLib3MFModel* raw_model = nullptr;
  check(NMR::lib3mf_createmodel(&raw_model), nullptr, "creating the model");
  const Handle model(raw_model);
  check(NMR::lib3mf_model_setunit(model.get(), NMR::MODELUNIT_MILLIMETER), model.get(), "setting the unit");
  for (const auto& o : objects) {
    NMR::PLib3MFModelMeshObject* raw_mesh = nullptr;
    check(NMR::lib3mf_model_addmeshobject(model.get(), &raw_mesh), model.get(), "adding object " + o.name);
    const Handle mesh(raw_mesh);
    check(NMR::lib3mf_object_setnameutf8(mesh.get(), o.name.c_str()), mesh.get(), "naming object " + o.name);
    std::vector<NMR::MODELMESHVERTEX> v(o.mesh.vertices.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      for (int k = 0; k < 3; ++k) v[i].m_fPosition[k] = static_cast<float>(o.mesh.vertices[i][k]);
    std::vector<NMR::MODELMESHTRIANGLE> t(o.mesh.faces.size());
    for (std::size_t i = 0; i < t.size(); ++i)
      for (int k = 0; k < 3; ++k) t[i].m_nIndices[k] = static_cast<DWORD>(o.mesh.faces[i][k]);
    check(NMR::lib3mf_meshobject_setgeometry(mesh.get(), v.data(), static_cast<DWORD>(v.size()), t.data(),
                                             static_cast<DWORD>(t.size())),
          mesh.get(), "setting the mesh of " + o.name);
    NMR::PLib3MFModelBuildItem* raw_item = nullptr;
    check(NMR::lib3mf_model_addbuilditem(model.get(), mesh.get(), nullptr, &raw_item), model.get(),
          "adding the build item of " + o.name);
    const Handle item(raw_item);
  }
  NMR::PLib3MFModelWriter* raw_writer = nullptr;
  check(NMR::lib3mf_model_querywriter(model.get(), "3mf", &raw_writer), model.get(), "creating the writer");
  const Handle writer(raw_writer);
  core::write_path_atomically(path, [&](const std::string& tmp) {
    check(NMR::lib3mf_writer_writetofileutf8(writer.get(), tmp.c_str()), writer.get(), "writing " + path);
  });
}

ThreeMfModel read_3mf(const std::string& path) {
  NMR::PLib3MFModel* raw_model = nullptr;
  check(NMR::lib3mf_createmodel(&raw_model), nullptr, "creating the model");
  const Handle model(raw_model);
  NMR::PLib3MFModelReader* raw_reader = nullptr;
  check(NMR::lib3mf_model_queryreader(model.get(), "3mf", &raw_reader), model.get(), "creating the reader");
  const Handle reader(raw_reader);
  check(NMR::lib3mf_reader_readfromfileutf8(reader.get(), path.c_str()), reader.get(), "reading " + path);
  ThreeMfModel out;
  DWORD unit = 0;
  check(NMR::lib3mf_model_getunit(model.get(), &unit), model.get(), "reading the unit");
  out.unit = unit_name(unit);

  NMR::PLib3MFModelResourceIterator* raw_it = nullptr;
  check(NMR::lib3mf_model_getmeshobjects(model.get(), &raw_it), model.get(), "listing objects");
  const Handle it(raw_it);
  for (;;) {
    BOOL more = false;
    check(NMR::lib3mf_resourceiterator_movenext(it.get(), &more), it.get(), "listing objects");
    if (!more) break;
    NMR::PLib3MFModelResource* raw_res = nullptr;
    check(NMR::lib3mf_resourceiterator_getcurrent(it.get(), &raw_res), it.get(), "listing objects");
    const Handle res(raw_res);
    NamedMesh nm;
    ULONG needed = 0;
    check(NMR::lib3mf_object_getnameutf8(res.get(), nullptr, 0, &needed), res.get(), "reading a name");
    std::vector<char> name(needed + 1, '\0');
    check(NMR::lib3mf_object_getnameutf8(res.get(), name.data(), static_cast<ULONG>(name.size()), &needed),
          res.get(), "reading a name");
    nm.name = name.data();
    DWORD nv = 0, nt = 0;
    check(NMR::lib3mf_meshobject_getvertexcount(res.get(), &nv), res.get(), "reading " + nm.name);
    check(NMR::lib3mf_meshobject_gettrianglecount(res.get(), &nt), res.get(), "reading " + nm.name);
    std::vector<NMR::MODELMESHVERTEX> v(nv);
    std::vector<NMR::MODELMESHTRIANGLE> t(nt);
    if (nv > 0)
      check(NMR::lib3mf_meshobject_getvertices(res.get(), v.data(), nv, nullptr), res.get(),
            "reading " + nm.name);
    if (nt > 0)
      check(NMR::lib3mf_meshobject_gettriangleindices(res.get(), t.data(), nt, nullptr), res.get(),
            "reading " + nm.name);
    nm.mesh.vertices.reserve(nv);
    for (const auto& p : v)
      nm.mesh.vertices.emplace_back(p.m_fPosition[0], p.m_fPosition[1], p.m_fPosition[2]);
    nm.mesh.faces.reserve(nt);
    for (const auto& f : t)
      nm.mesh.faces.push_back({static_cast<int>(f.m_nIndices[0]), static_cast<int>(f.m_nIndices[1]),
                               static_cast<int>(f.m_nIndices[2])});
    out.objects.push_back(std::move(nm));
  }

  NMR::PLib3MFModelBuildItemIterator* raw_items = nullptr;
  check(NMR::lib3mf_model_getbuilditems(model.get(), &raw_items), model.get(), "listing build items");
  const Handle items(raw_items);
  for (;;) {
    BOOL more = false;
    check(NMR::lib3mf_builditemiterator_movenext(items.get(), &more), items.get(), "listing build items");
    if (!more) break;
    ++out.build_items;
  }
  return out;
}

}  // namespace umbrella::io
