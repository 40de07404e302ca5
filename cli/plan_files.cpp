// The files of a deployment plan (plan_files.hpp).
#include "plan_files.hpp"

#include "plan_pictures.hpp"

#include <filesystem>
#include <map>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/fab/parts/support_posts.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/step_writer.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;

std::string supports_csv(const simulate::DeploymentPlan& p) {
  std::ostringstream os;
  os << "# units: mm; posts stand on the floor (the plane through the lowest joint of the target state)\n"
        "support,joint,x_mm,y_mm,z_mm,post_height_mm\n";
  for (std::size_t k = 0; k < p.supports.size(); ++k) {
    const auto& s = p.supports[k];
    os << k + 1 << ',' << s.joint << ',' << s.position_mm.x() << ',' << s.position_mm.y() << ','
       << s.position_mm.z() << ',' << s.post_height_mm << '\n';
  }
  return os.str();
}

// The posts as parts: STEP (one named solid each) and STL for printing, the 1:1 floor template
// (DXF) for placing them; their bill of materials goes into the plan.
std::vector<fab::SupportPostSpec> post_specs(const simulate::DeploymentPlan& p) {
  std::vector<fab::SupportPostSpec> specs;
  for (const auto& s : p.supports) specs.push_back({s.joint, s.position_mm, s.post_height_mm});
  return specs;
}

core::TriangleMesh posts_mesh(const std::vector<fab::SupportPost>& posts) {
  core::TriangleMesh mesh;
  for (const auto& post : posts)
    io::append_mesh(mesh, io::triangulate(post.solid, io::MeshOptions{}, post.name));
  return mesh;
}

nlohmann::json write_support_parts(const std::vector<fab::SupportPost>& posts,
                                   const std::vector<fab::SupportPostSpec>& specs,
                                   const core::TriangleMesh& mesh, const fs::path& dir) {
  std::vector<io::StepPart> step;
  nlohmann::json bom = nlohmann::json::array();
  for (const auto& post : posts) {
    step.push_back(
        {post.name, post.solid, "support post (any rigid stock; SLS PA12 as printed)", {0.9, 0.5, 0.1}});
    bom.push_back({{"part", post.name},
                   {"joint", post.joint},
                   {"height_mm", post.height_mm},
                   {"cup_depth_mm", post.cup_depth_mm},
                   {"volume_mm3", post.solid.volume()},
                   {"quantity", 1}});
  }
  io::StepOptions so;
  so.assembly_name = "deployment-supports";
  io::write_step((dir / "supports.step").string(), step, so);
  io::write_stl_binary((dir / "supports.stl").string(), mesh, "deployment supports");
  io::write_dxf((dir / "supports-floor.dxf").string(), fab::support_floor_template(posts, specs));
  return {
      {"parts", bom},
      {"files", {"supports.step", "supports.stl", "supports-floor.dxf"}},
      {"note",
       "hexagonal posts standing on the floor, each ending in a cup the joint sits in (its rim at the "
       "joint's height); supports-floor.dxf is a 1:1 template of where they stand (check its 100 mm scale "
       "bar after printing)"}};
}

// The builder's checklist, one action per line in the order of the plan: bow the flat assembly
// (unsupported plans), place the posts, insert (or close part of the way) each umbrella's spacer
// step by step, remove the posts.
std::string assembly_order_csv(const simulate::DeploymentPlan& p) {
  std::ostringstream os;
  os << "# units: mm; the plan's order (plan.json has each step's simulated deviation and energy)\n"
        "order,step,action,part,umbrella,joint,x_mm,y_mm,height_mm\n";
  int order = 0;
  auto row = [&](int step, const std::string& action, const std::string& part, const std::string& umbrella,
                 const std::string& joint, const std::string& x, const std::string& y, const std::string& h) {
    os << ++order << ',' << step << ',' << action << ',' << part << ',' << umbrella << ',' << joint << ','
       << x << ',' << y << ',' << h << '\n';
  };
  if (p.supports.empty() && p.procedure.bow.any())
    row(0, "bow the flat assembly by hand the target's way", "", "", "", "", "",
        std::to_string(p.procedure.bow.amplitude_mm));
  for (std::size_t k = 0; k < p.supports.size(); ++k) {
    const auto& s = p.supports[k];
    row(0, "place post", "S" + std::to_string(k + 1), "", std::to_string(s.joint),
        std::to_string(s.position_mm.x()), std::to_string(s.position_mm.y()),
        std::to_string(s.post_height_mm));
  }
  std::map<int, double> done;  // umbrella -> fraction of the way already reached
  for (std::size_t k = 0; k < p.procedure.steps.size(); ++k) {
    const auto& step = p.procedure.steps[k];
    const int number = static_cast<int>(k) + 1;
    for (const auto& [u, f] : step.umbrellas) {
      if (done.count(u) && done[u] >= f) continue;
      row(number,
          f >= 1 ? "insert spacer" : "close plates to " + std::to_string(static_cast<int>(100 * f)) + " %",
          fab::umbrella_label(u) + "/spacer", fab::umbrella_label(u), "", "", "", "");
      done[u] = f;
    }
    if (k > 0 && step.supports.empty() && !p.procedure.steps[k - 1].supports.empty())
      row(number, "remove every post", "", "", "", "", "", "");
  }
  return os.str();
}

}  // namespace

void write_plan_files(const simulate::DeploymentPlan& p, nlohmann::json& j, const core::Design& design,
                      const simulate::DeploymentOptions& scene, const std::string& out) {
  fs::create_directories(out);
  const fs::path dir(out);
  core::write_file_atomically((dir / "supports.csv").string(),
                              [&](std::ostream& os) { os << supports_csv(p); });
  const std::vector<fab::SupportPostSpec> specs = post_specs(p);
  const std::vector<fab::SupportPost> posts = fab::build_support_posts(specs);
  const core::TriangleMesh post_mesh = posts_mesh(posts);
  if (!p.supports.empty()) j["bom"] = write_support_parts(posts, specs, post_mesh, dir);
  nlohmann::json pictures = nlohmann::json::array();
  for (const StepPicture& pic : write_step_pictures(p, design, scene.model, post_mesh, out))
    pictures.push_back({{"step", pic.step}, {"file", pic.file}, {"caption", pic.caption}});
  j["pictures"] = {{"files", pictures}, {"legend", step_picture_legend()}};
  core::write_file_atomically((dir / "assembly-order.csv").string(),
                              [&](std::ostream& os) { os << assembly_order_csv(p); });
  j["assembly_order"] = "assembly-order.csv";
  j["umbrellas"] = design.umbrellas.size();  // which design the plan is of (export --plan checks it)
  simulate::Model final_state(design, scene.model);
  final_state.set_state(p.outcome.state);
  simulate::DeploymentOptions recorded = scene;
  recorded.from_current_state = false;
  io::write_json((dir / "final.json").string(), simulate::deployed_state_to_json(final_state, recorded));
  io::write_json((dir / "plan.json").string(), j);
}

fab::DeploymentOrder deployment_order_from_plan(const nlohmann::json& plan, const std::string& source,
                                                std::size_t umbrellas) {
  // The procedure's own parser checks the document (format, steps, fractions).
  const simulate::DeploymentProcedure proc = simulate::procedure_from_plan_json(plan);
  UMBRELLA_REQUIRE(!plan.contains("umbrellas") || plan["umbrellas"].get<std::size_t>() == umbrellas, source,
                   ": a plan of a design with ", plan.value("umbrellas", 0), " umbrellas, not of this one (",
                   umbrellas, ")");
  fab::DeploymentOrder order;
  order.source = source;
  order.procedure = proc.name;
  order.steps = static_cast<int>(proc.steps.size());
  for (std::size_t k = 0; k < proc.steps.size(); ++k) {
    const int step = static_cast<int>(k) + 1;
    const auto& us = proc.steps[k].umbrellas;
    if (us.empty())
      for (std::size_t u = 0; u < umbrellas; ++u) order.spacer_step.emplace(static_cast<int>(u), step);
    for (const auto& [u, f] : us) {
      UMBRELLA_REQUIRE(u < static_cast<int>(umbrellas), source, ": step ", step, " names umbrella ", u,
                       " but the design has ", umbrellas);
      if (f >= 1) order.spacer_step.emplace(u, step);  // the first step that has it fully in
    }
  }
  const nlohmann::json supports = plan.value("supports", nlohmann::json::array());
  const nlohmann::json parts =
      plan.contains("bom") ? plan["bom"].value("parts", nlohmann::json::array()) : nlohmann::json::array();
  for (std::size_t k = 0; k < supports.size(); ++k) {
    const auto& s = supports[k];
    fab::SupportPostRow row;
    row.name = "S" + std::to_string(k + 1);
    row.joint = s.value("joint", -1);
    row.x_mm = s.at("position_mm").at(0).get<double>();
    row.y_mm = s.at("position_mm").at(1).get<double>();
    row.height_mm = s.value("post_height_mm", 0.0);
    if (k < parts.size()) {  // the part as built: a joint at the floor gets a pad of the minimum height
      row.height_mm = parts[k].value("height_mm", row.height_mm);
      row.volume_mm3 = parts[k].value("volume_mm3", 0.0);
    }
    order.posts.push_back(row);
  }
  return order;
}

}  // namespace umbrella::cli
