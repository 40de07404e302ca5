#include "umbrella/fab/parts/bom.hpp"

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "umbrella/io/json_io.hpp"

namespace umbrella::fab {

using io::csv_number;

namespace {
core::BoundingBox box(const Part& p) {
  core::BoundingBox b;
  for (const auto& q : p.outline.outer.points) b.extend({q.x(), q.y(), 0});
  return b;
}
std::string plate_name(int u, bool top) {
  return umbrella_label(u) + (top ? "/plate-top" : "/plate-bottom");
}
// The plan step an umbrella's spacer goes in at ("" when the plan leaves it out).
std::string step_of(const DeploymentOrder* order, int umbrella) {
  if (!order) return "";
  const auto it = order->spacer_step.find(umbrella);
  return it == order->spacer_step.end() ? "" : std::to_string(it->second);
}
}  // namespace

io::CsvTable bom_table(const PartSet& set, const ProcessProfile& prof, const DeploymentOrder* order) {
  io::CsvTable t;
  t.header = {"part",       "kind",   "material",  "umbrella",  "thickness_mm", "outline_area_mm2",
              "volume_mm3", "mass_g", "length_mm", "size_x_mm", "size_y_mm"};
  if (order) t.header.push_back("plan_step");
  for (const auto& p : set.parts) {
    const MaterialSpec& m = material_of(prof, p);
    const double v = p.analytic_volume();
    const auto b = box(p);
    const double length =
        p.kind == PartKind::Spacer ? p.thickness() : (p.kind == PartKind::ArmPair ? b.hi.y() - b.lo.y() : 0);
    std::vector<std::string> row{p.name,
                                 to_string(p.kind),
                                 m.name,
                                 p.umbrella >= 0 ? std::to_string(p.umbrella) : "",
                                 csv_number(p.thickness()),
                                 csv_number(io::area(p.outline)),
                                 csv_number(v),
                                 csv_number(v * 1e-9 * m.density_kg_m3 * 1e3, 4),
                                 csv_number(length),
                                 csv_number(b.hi.x() - b.lo.x()),
                                 csv_number(b.hi.y() - b.lo.y())};
    if (order) row.push_back(p.kind == PartKind::Spacer ? step_of(order, p.umbrella) : "");
    t.add(std::move(row));
  }
  if (order)
    for (const auto& post : order->posts)
      t.add({post.name, "support-post", "any rigid stock (temporary)", "", "", "",
             csv_number(post.volume_mm3), "", csv_number(post.height_mm), "", "", "0"});
  return t;
}

io::CsvTable assembly_table(const PartSet& set, const DeploymentOrder* order) {
  io::CsvTable t;
  t.header = {"beam",
              "part",
              "x_joint",
              "top_umbrella",
              "top_plate",
              "bottom_umbrella",
              "bottom_plate",
              "top_rest_length_mm",
              "bottom_rest_length_mm",
              "piece_length_mm"};
  for (const auto& b : set.beams)
    t.add({b.name, b.part, std::to_string(b.x_joint), std::to_string(b.top_umbrella),
           plate_name(b.top_umbrella, true), std::to_string(b.bottom_umbrella),
           plate_name(b.bottom_umbrella, false), csv_number(b.top_rest_length_mm),
           csv_number(b.bottom_rest_length_mm), csv_number(b.piece_length_mm)});
  if (order) {
    t.header.push_back("top_spacer_step");
    t.header.push_back("bottom_spacer_step");
    for (std::size_t i = 0; i < set.beams.size(); ++i) {
      t.rows[i].push_back(step_of(order, set.beams[i].top_umbrella));
      t.rows[i].push_back(step_of(order, set.beams[i].bottom_umbrella));
    }
  }
  return t;
}

nlohmann::json bom_json(const PartSet& set, const ProcessProfile& prof, double stock_sheet_area_mm2,
                        const DeploymentOrder* order) {
  using nlohmann::json;
  std::map<std::string, int> counts;
  std::map<std::string, double> area_by_material, volume_by_material;
  json spacers = json::array();
  double volume = 0, printed_volume = 0;
  for (const auto& p : set.parts) {
    ++counts[to_string(p.kind)];
    const std::string mat =
        material_of(prof, p).name + (p.kind == PartKind::Spacer ? "" : "-T" + csv_number(p.thickness(), 1));
    const double v = p.analytic_volume();
    volume += v;
    volume_by_material[mat] += v;
    if (p.kind != PartKind::Spacer) area_by_material[mat] += io::area(p.outline);
    if (prof.process == Process::Sls || p.kind == PartKind::Spacer) printed_volume += v;
    if (p.kind == PartKind::Spacer) {
      spacers.push_back({{"umbrella", p.umbrella}, {"part", p.name}, {"height_mm", p.thickness()}});
      if (order && order->spacer_step.count(p.umbrella))
        spacers.back()["plan_step"] = order->spacer_step.at(p.umbrella);
    }
  }
  json assembly = json::array();
  for (const auto& b : set.beams)
    assembly.push_back({{"beam", b.name},
                        {"part", b.part},
                        {"x_joint", b.x_joint},
                        {"top_umbrella", b.top_umbrella},
                        {"top_plate", plate_name(b.top_umbrella, true)},
                        {"bottom_umbrella", b.bottom_umbrella},
                        {"bottom_plate", plate_name(b.bottom_umbrella, false)},
                        {"top_rest_length_mm", b.top_rest_length_mm},
                        {"bottom_rest_length_mm", b.bottom_rest_length_mm},
                        {"piece_length_mm", b.piece_length_mm}});
  json j = {{"format", "umbrella-fab/bom"},
            {"version", 1},
            {"units", "mm"},
            {"design", set.design_name},
            {"process", prof.name},
            {"part_counts", counts},
            {"total_parts", set.parts.size()},
            {"part_area_mm2_by_sheet_material", area_by_material},
            {"volume_mm3_by_material", volume_by_material},
            {"total_volume_mm3", volume},
            {"print_volume_mm3", printed_volume},
            {"spacer_heights", spacers},
            {"assembly", assembly}};
  if (stock_sheet_area_mm2 > 0) j["stock_sheet_area_mm2"] = stock_sheet_area_mm2;
  if (order) {
    json posts = json::array();
    for (const auto& post : order->posts)
      posts.push_back({{"part", post.name},
                       {"joint", post.joint},
                       {"position_mm", {post.x_mm, post.y_mm}},
                       {"height_mm", post.height_mm},
                       {"volume_mm3", post.volume_mm3},
                       {"quantity", 1}});
    json steps = json::array();
    for (const auto& [u, k] : order->spacer_step)
      steps.push_back({{"umbrella", u}, {"part", umbrella_label(u) + "/spacer"}, {"step", k}});
    j["deployment"] = {
        {"plan", order->source},
        {"procedure", order->procedure},
        {"steps", order->steps},
        {"spacer_steps", steps},
        {"support_posts", posts},
        {"note",
         "the spacers go in in the plan's order (step numbers as in the plan); the support posts, "
         "if any, stand before the first step and are removed once every spacer is in"}};
    j["part_counts"]["support-post"] = order->posts.size();
  }
  return j;
}

std::vector<std::string> write_bom(const std::string& csv_path, const PartSet& set,
                                   const ProcessProfile& prof, double stock_sheet_area_mm2,
                                   const DeploymentOrder* order) {
  namespace fs = std::filesystem;
  const fs::path p(csv_path);
  const fs::path stem = p.parent_path() / p.stem();
  const std::string asm_csv = stem.string() + "-assembly.csv", json_path = stem.string() + ".json";
  io::write_csv(csv_path, bom_table(set, prof, order));
  io::write_csv(asm_csv, assembly_table(set, order));
  io::write_json(json_path, bom_json(set, prof, stock_sheet_area_mm2, order));
  return {csv_path, asm_csv, json_path};
}

}  // namespace umbrella::fab
