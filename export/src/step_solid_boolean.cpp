// io::fuse and io::contact: Boolean unions and part-to-part contact measures behind project
// types (OpenCASCADE's Boolean component, shape healing and extrema stay in this file).
#include <BOPAlgo_Builder.hxx>
#include <BOPAlgo_GlueEnum.hxx>
#include <BRepAlgoAPI_Common.hxx>
#include <BRepAlgoAPI_Fuse.hxx>
#include <BRepBndLib.hxx>
#include <BRepCheck_Analyzer.hxx>
#include <BRepClass3d_SolidClassifier.hxx>
#include <BRepExtrema_DistShapeShape.hxx>
#include <BRepGProp.hxx>
#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <Message_Gravity.hxx>
#include <Message_Report.hxx>
#include <ShapeUpgrade_UnifySameDomain.hxx>
#include <Standard_Failure.hxx>
#include <TopExp.hxx>
#include <TopExp_Explorer.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopTools_ListOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Compound.hxx>
#include <TopoDS_Vertex.hxx>
#include <chrono>
#include <cmath>
#include <sstream>

#include "step_solid_impl.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::io {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The Boolean component's alerts as one line ("BOPAlgo_AlertTooFewArguments; ...").
template <typename Algo>
std::string alerts(const Algo& algo, Message_Gravity gravity) {
  std::ostringstream os;
  if (gravity == Message_Fail)
    algo.DumpErrors(os);
  else
    algo.DumpWarnings(os);
  std::string s = os.str();
  for (char& c : s)
    if (c == '\n') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s.empty() ? std::string("no details") : s;
}

int alert_count(const Handle(Message_Report) & report, Message_Gravity gravity) {
  return report.IsNull() ? 0 : report->GetAlerts(gravity).Size();
}

double volume_of(const TopoDS_Shape& s) {
  GProp_GProps props;
  BRepGProp::VolumeProperties(s, props);
  return props.Mass();
}

double area_of(const TopoDS_Shape& s) {
  GProp_GProps props;
  BRepGProp::SurfaceProperties(s, props);
  return props.Mass();
}

int count_of(const TopoDS_Shape& s, TopAbs_ShapeEnum type) {
  int n = 0;
  for (TopExp_Explorer ex(s, type); ex.More(); ex.Next()) ++n;
  return n;
}

}  // namespace

int Solid::shell_count() const {
  return empty() ? 0 : count_of(impl_->shape, TopAbs_SHELL);
}

void FuseOptions::validate() const {
  UMBRELLA_REQUIRE(std::isfinite(fuzzy_mm) && fuzzy_mm > 0 && fuzzy_mm < 0.1,
                   "fuse fuzzy_mm: must lie in (0, 0.1) mm (got ", fuzzy_mm, ")");
}

FuseResult fuse(const std::vector<Solid>& solids, const FuseOptions& o, const std::string& what) {
  o.validate();
  UMBRELLA_REQUIRE_AS(GeometryError, !solids.empty(), what, ": nothing to fuse");
  FuseResult r;
  TopoDS_Shape shape;
  try {
    auto t0 = std::chrono::steady_clock::now();
    if (solids.size() == 1) {
      shape = solids[0].impl().shape;
    } else {
      // Objects {first}, tools {the rest}: BRepAlgoAPI_Fuse unites both groups in one pass of the
      // General Fuse algorithm (one intersection phase for all pairs, not n−1 successive fuses).
      TopTools_ListOfShape objects, tools;
      objects.Append(solids[0].impl().shape);
      for (std::size_t i = 1; i < solids.size(); ++i) tools.Append(solids[i].impl().shape);
      BRepAlgoAPI_Fuse op;
      op.SetArguments(objects);
      op.SetTools(tools);
      op.SetRunParallel(Standard_False);  // the machine's cores belong to other jobs
      op.SetFuzzyValue(o.fuzzy_mm);
      op.SetNonDestructive(Standard_True);  // the part solids stay usable for STEP and split STL
      op.SetToFillHistory(Standard_False);  // inputs are matched to bodies by classification
      op.SetCheckInverted(Standard_False);  // the inputs are prisms we built, never inverted
      op.SetUseOBB(Standard_True);
      if (o.glue) op.SetGlue(BOPAlgo_GlueShift);
      op.Build();
      UMBRELLA_REQUIRE_AS(GeometryError, op.IsDone() && !op.HasErrors(), what,
                          ": Boolean fuse failed (BRepAlgoAPI_Fuse: ", alerts(op, Message_Fail), ")");
      r.warnings = alert_count(op.GetReport(), Message_Warning);
      shape = op.Shape();
    }
    r.seconds_fuse = seconds_since(t0);

    if (o.unify) {
      t0 = std::chrono::steady_clock::now();
      ShapeUpgrade_UnifySameDomain usd(shape, Standard_True, Standard_True, Standard_False);
      usd.Build();
      shape = usd.Shape();
      UMBRELLA_REQUIRE_AS(GeometryError, !shape.IsNull(), what,
                          ": ShapeUpgrade_UnifySameDomain returned no shape");
      r.seconds_unify = seconds_since(t0);
    }

    t0 = std::chrono::steady_clock::now();
    BRepCheck_Analyzer check(shape);
    UMBRELLA_REQUIRE_AS(GeometryError, check.IsValid() == Standard_True, what,
                        ": the fused shape is invalid (BRepCheck_Analyzer after ",
                        o.unify ? "ShapeUpgrade_UnifySameDomain" : "BRepAlgoAPI_Fuse", ")");

    BRep_Builder bb;
    TopoDS_Compound all;
    bb.MakeCompound(all);
    std::vector<Bnd_Box> boxes;
    // The whole shape passed BRepCheck_Analyzer, so its solids are valid: record that, so writers
    // that check their input (write_step) do not analyse thousands of faces again.
    auto checked = [](const TopoDS_Shape& s) {
      auto impl = std::make_shared<Solid::Impl>();
      impl->shape = s;
      impl->valid = 1;
      return Solid(impl);
    };
    for (TopExp_Explorer ex(shape, TopAbs_SOLID); ex.More(); ex.Next()) {
      FusedBody body;
      body.solid = checked(ex.Current());
      body.shells = count_of(ex.Current(), TopAbs_SHELL);
      Bnd_Box box;
      BRepBndLib::Add(ex.Current(), box);
      box.Enlarge(10 * o.fuzzy_mm);
      boxes.push_back(box);
      bb.Add(all, ex.Current());
      r.bodies.push_back(std::move(body));
    }
    UMBRELLA_REQUIRE_AS(GeometryError, !r.bodies.empty(), what, ": the fused shape holds no solid");
    // A fuse may also return faces, edges or vertices that belong to no solid (a degenerate
    // contact): the print must be solids only.
    const int faces_in_solids = [&] {
      int n = 0;
      for (const auto& b : r.bodies) n += count_of(b.solid.impl().shape, TopAbs_FACE);
      return n;
    }();
    UMBRELLA_REQUIRE_AS(GeometryError, count_of(shape, TopAbs_FACE) == faces_in_solids, what,
                        ": the fused shape has faces outside its solids");

    // Every input joins the body holding one of its vertices: a vertex survives the union on the
    // boundary (ON) or inside another input (IN), never outside the body it belongs to. The
    // bodies are disjoint, so a vertex inside one body's box only needs no classification (which
    // costs a ray cast against every face of a body of thousands).
    const double tol = std::max(10 * o.fuzzy_mm, 1e-6);
    for (std::size_t i = 0; i < solids.size(); ++i) {
      TopExp_Explorer vx(solids[i].impl().shape, TopAbs_VERTEX);
      UMBRELLA_REQUIRE_AS(GeometryError, vx.More(), what, ": input ", i, " has no vertex");
      const gp_Pnt p = BRep_Tool::Pnt(TopoDS::Vertex(vx.Current()));
      std::vector<int> candidates;
      for (std::size_t k = 0; k < r.bodies.size(); ++k)
        if (!boxes[k].IsOut(p)) candidates.push_back(static_cast<int>(k));
      int found = candidates.size() == 1 ? candidates[0] : -1;
      for (std::size_t c = 0; c < candidates.size() && found < 0 && candidates.size() > 1; ++c) {
        BRepClass3d_SolidClassifier clf(r.bodies[candidates[c]].solid.impl().shape, p, tol);
        if (clf.State() != TopAbs_OUT) found = candidates[c];
      }
      UMBRELLA_REQUIRE_AS(GeometryError, found >= 0, what, ": input ", i,
                          " lies in no solid of the fused shape (lost by the fuse)");
      r.bodies[found].inputs.push_back(static_cast<int>(i));
    }
    r.seconds_check = seconds_since(t0);
    r.shape = r.bodies.size() == 1 ? r.bodies[0].solid : checked(all);
  } catch (const Standard_Failure& e) {
    throw GeometryError(str_cat(what, ": fuse: OpenCASCADE: ", e.GetMessageString()));
  }
  return r;
}

SolidContact contact(const Solid& a, const Solid& b, double fuzzy_mm, const std::string& what) {
  SolidContact c;
  try {
    const TopoDS_Shape& sa = a.impl().shape;
    const TopoDS_Shape& sb = b.impl().shape;
    {
      TopTools_ListOfShape objects, tools;
      objects.Append(sa);
      tools.Append(sb);
      BRepAlgoAPI_Common op;
      op.SetArguments(objects);
      op.SetTools(tools);
      op.SetRunParallel(Standard_False);
      op.SetFuzzyValue(fuzzy_mm);
      op.SetNonDestructive(Standard_True);
      op.Build();
      UMBRELLA_REQUIRE_AS(GeometryError, op.IsDone() && !op.HasErrors(), what, ": Boolean common failed (",
                          alerts(op, Message_Fail), ")");
      c.overlap_mm3 = volume_of(op.Shape());
    }
    // Touching faces: the General Fuse splits coinciding faces of the two arguments and keeps one
    // face for each coinciding piece, so a face among the images of both a's and b's faces is a
    // shared boundary face.
    BOPAlgo_Builder gf;
    gf.AddArgument(sa);
    gf.AddArgument(sb);
    gf.SetRunParallel(Standard_False);
    gf.SetFuzzyValue(fuzzy_mm);
    gf.SetNonDestructive(Standard_True);
    gf.Perform();
    UMBRELLA_REQUIRE_AS(GeometryError, !gf.HasErrors(), what, ": General Fuse failed (",
                        alerts(gf, Message_Fail), ")");
    auto face_images = [&gf](const TopoDS_Shape& s) {
      TopTools_IndexedMapOfShape faces, images;
      TopExp::MapShapes(s, TopAbs_FACE, faces);
      for (int i = 1; i <= faces.Extent(); ++i) {
        const TopTools_ListOfShape& m = gf.Modified(faces(i));
        if (m.IsEmpty()) {
          if (!gf.IsDeleted(faces(i))) images.Add(faces(i));
          continue;
        }
        for (TopTools_ListOfShape::Iterator it(m); it.More(); it.Next()) images.Add(it.Value());
      }
      return images;
    };
    const TopTools_IndexedMapOfShape fa = face_images(sa), fb = face_images(sb);
    for (int i = 1; i <= fa.Extent(); ++i)
      if (fb.Contains(fa(i))) c.shared_area_mm2 += area_of(fa(i));
    if (c.overlap_mm3 <= 0 && c.shared_area_mm2 <= 0) {
      BRepExtrema_DistShapeShape dist(sa, sb);
      UMBRELLA_REQUIRE_AS(GeometryError, dist.IsDone(), what, ": distance computation failed");
      c.distance_mm = dist.Value();
    }
  } catch (const Standard_Failure& e) {
    throw GeometryError(str_cat(what, ": contact: OpenCASCADE: ", e.GetMessageString()));
  }
  return c;
}

}  // namespace umbrella::io
