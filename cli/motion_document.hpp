#pragma once
// validate/motion.json: how the analysed structure moves, for report.html's 3D view. The rod
// centrelines (every vertex of every segment) and the joint positions at each sample of the
// deployment path, and the shape of each non-rigid stiffness mode, as little-endian float32
// arrays in base64 (compact: a path of 20 samples of the 37-umbrella dome is about 1.5 MB).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "umbrella/simulate/analysis.hpp"

namespace umbrella::cli {

/// One configuration's centrelines, mm: per segment its vertices (edges + 1), and every joint.
struct Pose {
  std::vector<std::vector<core::Vec3>> segments;
  std::vector<core::Vec3> joints;
};
/// The model's current configuration.
Pose pose_of(const simulate::Model& m);
/// The linearised motion of the centrelines along the variable-space direction `v` at the
/// model's state (central differences), scaled so that the largest vertex moves by 1 (no unit).
/// The model's variables are restored.
Pose mode_shape(simulate::Model& m, const Eigen::VectorXd& v);

struct Motion {
  struct Sample {
    double deployment_fraction = 0;  ///< 0 = rest, 1 = deployed, > 1 past it
    bool converged = false;
    Pose pose;
  };
  struct Mode {
    int index = 0;  ///< position in analysis.json's stiffness.eigenvalues (0-based)
    double eigenvalue = 0;
    Pose shape;
  };
  std::vector<Sample> path;  ///< rest to past-deployed, as analysis.json's deployment_path
  std::vector<Mode> modes;   ///< the non-rigid ones, lowest first
};

/// The document of a deployment path (states recorded) and stiffness modes of `m` (at the
/// deployed state the modes were computed at).
nlohmann::json motion_to_json(simulate::Model& m, const simulate::DeploymentPath& path,
                              const simulate::StiffnessModes& modes);
/// Reads validate/motion.json; throws InvalidInput naming the file and the field.
Motion read_motion(const std::string& path);
/// The same from a parsed document; `file` names it in messages.
Motion motion_from_json(const nlohmann::json& j, const std::string& file);

}  // namespace umbrella::cli
