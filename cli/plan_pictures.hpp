#pragma once
// Pictures of a deployment plan's steps (issue 18: "a picture per few steps"): the structure at
// the end of a step, placed on the target, with the umbrellas whose spacers are in, the ones
// that go in at this step and the ones still free in three colours, and the temporary posts
// while they stand. Every picture of a plan shares one scale and view, so the sequence reads
// like a flip book.
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::cli {

struct StepPicture {
  int step = 0;         ///< 1-based, as in plan.json
  std::string file;     ///< name inside the plan folder, e.g. "step-01.png"
  std::string caption;  ///< what the picture shows
};

/// The colours of the pictures, for the captions and the report's legend.
std::string step_picture_legend();

/// Which steps get a picture: every one up to `max_pictures`, else every k-th and the last.
std::vector<int> pictured_steps(int step_count, int max_pictures = 8);

/// Renders the pictured steps of `plan` into `dir` (PNG, atomically) and returns them in order.
/// `posts`: the support posts' meshes in the target's frame (mm), shown in the steps that hold
/// supports. Steps whose state was not simulated (a failed earlier step) get no picture.
std::vector<StepPicture> write_step_pictures(const simulate::DeploymentPlan& plan, const core::Design& design,
                                             const simulate::ModelOptions& model,
                                             const core::TriangleMesh& posts, const std::string& dir);

}  // namespace umbrella::cli
