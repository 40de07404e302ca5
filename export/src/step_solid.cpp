// io::Solid: OpenCASCADE prisms and cuts behind a project-type interface.
#include "umbrella/io/step_solid.hpp"

#include <BRepAlgoAPI_Cut.hxx>
#include <BRepBndLib.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepBuilderAPI_MakePolygon.hxx>
#include <BRepCheck_Analyzer.hxx>
#include <BRepGProp.hxx>
#include <BRepPrimAPI_MakePrism.hxx>
#include <BRep_Builder.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_PrinterOStream.hxx>
#include <Standard_Failure.hxx>
#include <TopExp_Explorer.hxx>
#include <TopTools_ListOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Compound.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Wire.hxx>
#include <gp_Ax3.hxx>
#include <gp_Pln.hxx>
#include <mutex>

#include "step_solid_impl.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::io {

double signed_area(const Polygon2& p) {
  double a = 0;
  const std::size_t n = p.points.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& u = p.points[i];
    const auto& v = p.points[(i + 1) % n];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * a;
}

double area(const Region2& r) {
  double a = std::abs(signed_area(r.outer));
  for (const auto& h : r.holes) a -= std::abs(signed_area(h));
  return a;
}

Solid::Solid() = default;
Solid::Solid(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
bool Solid::empty() const {
  return !impl_ || impl_->shape.IsNull();
}
const Solid::Impl& Solid::impl() const {
  UMBRELLA_REQUIRE_AS(GeometryError, !empty(), "empty solid");
  return *impl_;
}

double Solid::volume() const {
  if (empty()) return 0;
  if (impl_->volume < 0) {
    GProp_GProps props;
    BRepGProp::VolumeProperties(impl_->shape, props);
    impl_->volume = props.Mass();
  }
  return impl_->volume;
}

bool Solid::valid() const {
  if (empty()) return false;
  if (impl_->valid < 0) {
    BRepCheck_Analyzer check(impl_->shape);
    impl_->valid = check.IsValid() == Standard_True ? 1 : 0;
  }
  return impl_->valid == 1;
}

int Solid::solid_count() const {
  if (empty()) return 0;
  int n = 0;
  for (TopExp_Explorer ex(impl_->shape, TopAbs_SOLID); ex.More(); ex.Next()) ++n;
  return n;
}

core::BoundingBox Solid::bounds() const {
  core::BoundingBox b;
  if (empty()) return b;
  Bnd_Box box;
  BRepBndLib::AddOptimal(impl_->shape, box, Standard_False, Standard_False);
  double x0, y0, z0, x1, y1, z1;
  box.Get(x0, y0, z0, x1, y1, z1);
  b.extend({x0, y0, z0});
  b.extend({x1, y1, z1});
  return b;
}

namespace {

gp_Pnt to_pnt(const core::Vec3& v) {
  return gp_Pnt(v.x(), v.y(), v.z());
}

// Consecutive points closer than this are merged: OCCT refuses zero-length polygon edges.
constexpr double kMergeDistance = 1e-7;

TopoDS_Wire make_wire(const Polygon2& poly, const Placement& pl, double z, const std::string& what) {
  BRepBuilderAPI_MakePolygon mp;
  int added = 0;
  for (std::size_t i = 0; i < poly.points.size(); ++i) {
    const auto& p = poly.points[i];
    const auto& next = poly.points[(i + 1) % poly.points.size()];
    if ((p - next).norm() < kMergeDistance) continue;
    mp.Add(to_pnt(pl.to_world(p, z)));
    ++added;
  }
  UMBRELLA_REQUIRE_AS(GeometryError, added >= 3, what, ": contour with fewer than 3 distinct points");
  mp.Close();
  UMBRELLA_REQUIRE_AS(GeometryError, mp.IsDone(), what, ": could not build a closed contour");
  return mp.Wire();
}

}  // namespace

Solid extrude(const Region2& region, const Placement& pl, double z0, double z1, const std::string& what) {
  UMBRELLA_REQUIRE_AS(GeometryError, z1 > z0, what, ": extrusion height ", z1 - z0, " mm must be > 0");
  UMBRELLA_REQUIRE_AS(GeometryError, signed_area(region.outer) > 0, what,
                      ": outer contour must be counter-clockwise with positive area");
  for (const auto& h : region.holes)
    UMBRELLA_REQUIRE_AS(GeometryError, signed_area(h) < 0, what, ": holes must be clockwise");
  try {
    const gp_Ax3 ax(to_pnt(pl.to_world({0, 0}, z0)),
                    gp_Dir(pl.z_axis().x(), pl.z_axis().y(), pl.z_axis().z()),
                    gp_Dir(pl.x_axis.x(), pl.x_axis.y(), pl.x_axis.z()));
    BRepBuilderAPI_MakeFace mf(gp_Pln(ax), make_wire(region.outer, pl, z0, what));
    for (const auto& h : region.holes) mf.Add(make_wire(h, pl, z0, what));
    UMBRELLA_REQUIRE_AS(GeometryError, mf.IsDone(), what, ": could not build the planar face");
    const core::Vec3 dz = (z1 - z0) * pl.z_axis();
    BRepPrimAPI_MakePrism prism(mf.Face(), gp_Vec(dz.x(), dz.y(), dz.z()));
    prism.Build();
    UMBRELLA_REQUIRE_AS(GeometryError, prism.IsDone(), what, ": prism construction failed");
    return make_solid(prism.Shape());
  } catch (const Standard_Failure& e) {
    throw GeometryError(str_cat(what, ": OpenCASCADE: ", e.GetMessageString()));
  }
}

Solid subtract(const Solid& a, const std::vector<Solid>& tools, const std::string& what) {
  if (tools.empty()) return a;
  try {
    TopTools_ListOfShape args, tl;
    args.Append(a.impl().shape);
    for (const auto& t : tools) tl.Append(t.impl().shape);
    BRepAlgoAPI_Cut cut;
    cut.SetArguments(args);
    cut.SetTools(tl);
    cut.SetRunParallel(Standard_False);
    cut.SetToFillHistory(Standard_False);  // no history needed: saves time per cut
    cut.SetCheckInverted(Standard_False);  // tools are prisms we built, never inverted
    cut.SetUseOBB(Standard_True);
    cut.Build();
    UMBRELLA_REQUIRE_AS(GeometryError, cut.IsDone() && !cut.HasErrors(), what, ": Boolean cut failed");
    TopoDS_Shape result = cut.Shape();
    // A cut returns a compound; unwrap the single solid so the part is one TopoDS_Solid.
    int n = 0;
    TopoDS_Shape single;
    for (TopExp_Explorer ex(result, TopAbs_SOLID); ex.More(); ex.Next(), ++n) single = ex.Current();
    UMBRELLA_REQUIRE_AS(GeometryError, n == 1, what, ": cut produced ", n, " solids, expected 1");
    return make_solid(single);
  } catch (const Standard_Failure& e) {
    throw GeometryError(str_cat(what, ": OpenCASCADE: ", e.GetMessageString()));
  }
}

Solid compound(const std::vector<Solid>& solids) {
  BRep_Builder b;
  TopoDS_Compound c;
  b.MakeCompound(c);
  for (const auto& s : solids) b.Add(c, s.impl().shape);
  return make_solid(c);
}

void silence_occt_messages() {
  static std::once_flag once;
  std::call_once(once, [] {
    const Handle(Message_Messenger)& m = Message::DefaultMessenger();
    m->RemovePrinters(STANDARD_TYPE(Message_PrinterOStream));
  });
}

}  // namespace umbrella::io
