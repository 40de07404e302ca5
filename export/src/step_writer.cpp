// STEP through XCAF: one product per part (name + colour), an assembly on top, unit mm.
#include "umbrella/io/step_writer.hpp"

#include <APIHeaderSection_MakeHeader.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <Quantity_Color.hxx>
#include <STEPCAFControl_Reader.hxx>
#include <STEPCAFControl_Writer.hxx>
#include <STEPControl_Controller.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_SequenceOfAsciiString.hxx>
#include <TCollection_AsciiString.hxx>
#include <TCollection_ExtendedString.hxx>
#include <TCollection_HAsciiString.hxx>
#include <TDF_Label.hxx>
#include <TDF_LabelSequence.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopLoc_Location.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_ColorTool.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <mutex>

#include "step_solid_impl.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

#ifndef UMBRELLA_VERSION
#define UMBRELLA_VERSION "unknown"
#endif

namespace umbrella::io {

namespace {

// OCCT's STEP parameters are process-global statics; serialise every read and write.
std::mutex& step_mutex() {
  static std::mutex m;
  return m;
}

const char* occt_schema_name(const std::string& s) {
  if (s == "AP214") return "AP214IS";
  if (s == "AP203") return "AP203";
  if (s == "AP242") return "AP242DIS";
  return nullptr;
}

Handle(TDocStd_Document) new_xcaf_document() {
  Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
  Handle(TDocStd_Document) doc;
  app->NewDocument("MDTV-XCAF", doc);
  return doc;
}

std::string to_ascii(const TCollection_ExtendedString& s) {
  TCollection_AsciiString a(s, '?');
  return a.ToCString();
}

}  // namespace

void StepOptions::validate() const {
  UMBRELLA_REQUIRE(occt_schema_name(schema) != nullptr, "step schema: unknown '", schema,
                   "' (expected AP214, AP203 or AP242)");
  UMBRELLA_REQUIRE(!assembly_name.empty(), "step assembly_name: must not be empty");
}

StepReport write_step(const std::string& path, const std::vector<StepPart>& parts,
                      const StepOptions& options) {
  options.validate();
  UMBRELLA_REQUIRE(!parts.empty(), "write_step ", path, ": no parts to write");
  silence_occt_messages();
  StepReport report;
  std::lock_guard<std::mutex> lock(step_mutex());
  try {
    Handle(TDocStd_Document) doc = new_xcaf_document();
    // Millimetres in the document: the writer then needs no unit conversion.
    XCAFDoc_DocumentTool::SetLengthUnit(doc, 0.001);
    Handle(XCAFDoc_ShapeTool) shapes = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    Handle(XCAFDoc_ColorTool) colors = XCAFDoc_DocumentTool::ColorTool(doc->Main());
    const TDF_Label root = shapes->NewShape();
    TDataStd_Name::Set(root, TCollection_ExtendedString(options.assembly_name.c_str()));
    for (const auto& p : parts) {
      UMBRELLA_REQUIRE_AS(GeometryError, !p.solid.empty(), p.name, ": empty solid");
      UMBRELLA_REQUIRE_AS(GeometryError, p.solid.valid(), p.name, ": invalid solid (BRepCheck_Analyzer)");
      const TDF_Label proto = shapes->AddShape(p.solid.impl().shape, Standard_False);
      TDataStd_Name::Set(proto, TCollection_ExtendedString(p.name.c_str()));
      colors->SetColor(proto, Quantity_Color(p.color[0], p.color[1], p.color[2], Quantity_TOC_RGB),
                       XCAFDoc_ColorSurf);
      const TDF_Label inst = shapes->AddComponent(root, proto, TopLoc_Location());
      TDataStd_Name::Set(inst, TCollection_ExtendedString(p.name.c_str()));
      ++report.parts;
      report.total_volume_mm3 += p.solid.volume();
    }
    shapes->UpdateAssemblies();

    STEPControl_Controller::Init();
    STEPCAFControl_Writer writer;
    writer.SetNameMode(Standard_True);
    writer.SetColorMode(Standard_True);
    UMBRELLA_REQUIRE_AS(IoError,
                        Interface_Static::SetCVal("write.step.schema", occt_schema_name(options.schema)),
                        "STEP: cannot set schema ", options.schema);
    UMBRELLA_REQUIRE_AS(IoError, Interface_Static::SetCVal("write.step.unit", "MM"),
                        "STEP: cannot set unit mm");
    Interface_Static::SetCVal("write.step.product.name", options.assembly_name.c_str());
    // Every face is planar: 2-D parameter curves (pcurves) double the file and its read time and
    // carry nothing a reader cannot recompute.
    Interface_Static::SetIVal("write.surfacecurve.mode", options.write_pcurves ? 1 : 0);
    UMBRELLA_REQUIRE_AS(IoError, writer.Transfer(doc, STEPControl_AsIs), "STEP transfer failed for ", path);
    // FILE_NAME names the design and the program instead of OCCT's defaults ("Open CASCADE Shape
    // Model", author "Author"): CAD packages show it as the file's title and origin.
    APIHeaderSection_MakeHeader header(writer.ChangeWriter().Model());
    header.SetName(new TCollection_HAsciiString(options.assembly_name.c_str()));
    header.SetAuthorValue(1, new TCollection_HAsciiString(""));
    header.SetOrganizationValue(1, new TCollection_HAsciiString(""));
    header.SetOriginatingSystem(new TCollection_HAsciiString("umbrella-fab " UMBRELLA_VERSION));
    core::write_path_atomically(path, [&](const std::string& tmp) {
      const IFSelect_ReturnStatus st = writer.Write(tmp.c_str());
      UMBRELLA_REQUIRE_AS(IoError, st == IFSelect_RetDone, "STEP write failed for ", path, " (status ",
                          static_cast<int>(st), ")");
    });
  } catch (const Standard_Failure& e) {
    throw IoError(str_cat("STEP ", path, ": OpenCASCADE: ", e.GetMessageString()));
  }
  return report;
}

std::vector<StepReadPart> read_step(const std::string& path) {
  silence_occt_messages();
  std::lock_guard<std::mutex> lock(step_mutex());
  std::vector<StepReadPart> out;
  try {
    STEPControl_Controller::Init();
    Handle(TDocStd_Document) doc = new_xcaf_document();
    STEPCAFControl_Reader reader;
    reader.SetNameMode(Standard_True);
    reader.SetColorMode(Standard_True);
    UMBRELLA_REQUIRE_AS(IoError, reader.ReadFile(path.c_str()) == IFSelect_RetDone, "cannot read STEP file ",
                        path);
    UMBRELLA_REQUIRE_AS(IoError, reader.Transfer(doc), "STEP transfer failed for ", path);
    Handle(XCAFDoc_ShapeTool) shapes = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    Handle(XCAFDoc_ColorTool) colors = XCAFDoc_DocumentTool::ColorTool(doc->Main());
    TDF_LabelSequence labels;
    shapes->GetShapes(labels);
    for (Standard_Integer i = 1; i <= labels.Length(); ++i) {
      const TDF_Label& l = labels.Value(i);
      if (shapes->IsAssembly(l) || !XCAFDoc_ShapeTool::IsSimpleShape(l)) continue;
      StepReadPart p;
      Handle(TDataStd_Name) name;
      if (l.FindAttribute(TDataStd_Name::GetID(), name)) p.name = to_ascii(name->Get());
      p.solid = make_solid(XCAFDoc_ShapeTool::GetShape(l));
      Quantity_Color c;
      if (colors->GetColor(l, XCAFDoc_ColorSurf, c) || colors->GetColor(l, XCAFDoc_ColorGen, c)) {
        p.has_color = true;
        p.color = {c.Red(), c.Green(), c.Blue()};
      }
      out.push_back(std::move(p));
    }
  } catch (const Standard_Failure& e) {
    throw IoError(str_cat("STEP ", path, ": OpenCASCADE: ", e.GetMessageString()));
  }
  return out;
}

std::string step_file_length_unit(const std::string& path) {
  silence_occt_messages();
  std::lock_guard<std::mutex> lock(step_mutex());
  STEPControl_Controller::Init();
  STEPControl_Reader reader;
  UMBRELLA_REQUIRE_AS(IoError, reader.ReadFile(path.c_str()) == IFSelect_RetDone, "cannot read STEP file ",
                      path);
  TColStd_SequenceOfAsciiString length, angle, solid_angle;
  reader.FileUnits(length, angle, solid_angle);
  return length.IsEmpty() ? std::string() : std::string(length.First().ToCString());
}

}  // namespace umbrella::io
