#pragma once
// The stages of `run` (run.hpp), one file each (run_stage_*.cpp): each reads the files of the
// stages before it and writes into its own folder of the output directory.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::cli::run {

/// "stage_dir/file".
std::string rel(const std::string& stage_dir, const std::string& file);
/// simulate::deploy with a progress bar named `stage` on stderr.
simulate::DeploymentReport deploy_with_progress(simulate::Model& model, simulate::DeploymentOptions opt,
                                                const std::string& stage);

/// design/: the design (from the target surface, or the input design copied), its summary and
/// the flattening picture.
void stage_design(const RunPaths& p, const RunOptions& o, const nlohmann::json& c);
/// preview/ or validate/: a deployment of `design_file`, its report, state and mesh. Only the
/// preview may end unconverged: it then returns why; the validation throws SolverError.
std::string stage_deploy(const RunPaths& p, const std::string& design_file, const std::string& dir,
                         const simulate::DeploymentOptions& opt);
/// optimize/: the optimised heights and the optimisation report.
void stage_optimize(const RunPaths& p, const RunOptions& o, const nlohmann::json& c);
/// plan/: the deployment plan to the optimiser's released equilibrium (plan.json, final.json,
/// supports.csv, and the support posts when it needs any). Returns "" or, when no procedure
/// reaches the target, why (information: the later stages still run). --quick tries every spacer
/// at once and then supports, not the insertion orders.
std::string stage_plan(const RunPaths& p, const RunOptions& o, const nlohmann::json& c);
/// validate/: the optimised design deployed from its flat rest state by the plan (`plan_file`,
/// plan/plan.json: its procedure re-simulated step by step, nothing guiding the structure), the
/// state a builder who follows the plan gets; report.json says which procedure ("procedure")
/// and placement its figures use. Throws SolverError when it does not converge.
void stage_validate(const RunPaths& p, const std::string& design_file, const std::string& plan_file,
                    const simulate::DeploymentOptions& opt);
/// What run.json and report.html say the validated figure comes from (validate/report.json).
std::string validated_procedure(const nlohmann::json& validate_report);
/// validate/analysis.json, path.svg and motion.json: the analysis of the validated state.
void stage_analyze(const RunPaths& p, const RunOptions& o, const nlohmann::json& c);
/// fab/: the export's files for the process.
std::vector<std::string> export_outputs(const fab::ProcessProfile& prof);
/// `plan_file` (plan/plan.json): its order and posts go into the BOM and the assembly map.
void stage_export(const RunPaths& p, const fab::ProcessProfile& prof, const std::string& plan_file);
/// layout/: CNC sheets or the SLS build volume; layout_output is the file it promises.
void stage_layout(const RunPaths& p, const fab::ProcessProfile& prof, const nlohmann::json& c);
std::string layout_output(const fab::ProcessProfile& prof);

}  // namespace umbrella::cli::run
