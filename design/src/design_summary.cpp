// The design summary document (see design_summary.hpp).
#include "umbrella/design/design_summary.hpp"

namespace umbrella::design {

nlohmann::json design_summary_json(const DesignResult& r) {
  const auto& rep = r.report;
  return {{"units", "mm"},
          {"umbrellas", rep.cells},
          {"joints", r.design.joints.size()},
          {"segments", r.design.segments.size()},
          {"cell_size_flat_mm", rep.cell_size_flat},
          {"rest_footprint_edge_mm", rep.rest_edge},
          {"target_scale", rep.target_scale},
          {"target_translation_mm",
           {rep.target_translation.x(), rep.target_translation.y(), rep.target_translation.z()}},
          {"scale_factor", {{"min", rep.sigma_min}, {"max", rep.sigma_max}, {"ratio", rep.sigma_ratio()}}},
          {"clamped_cells", rep.clamped_cells},
          {"cells_outside", rep.cells_outside},
          {"cells_disconnected", rep.cells_disconnected},
          {"flattening",
           {{"method", rep.flatten.method},
            {"flipped_triangles", rep.flatten.flipped_triangles},
            {"quasi_conformal_max", rep.flatten.qc_max},
            {"quasi_conformal_mean", rep.flatten.qc_mean},
            {"log_scale_min", rep.flatten.log_scale_min},
            {"log_scale_max", rep.flatten.log_scale_max},
            {"area_distortion_ratio", rep.flatten.area_distortion_ratio}}},
          {"target_bbox_diagonal_mm", r.design.target_bbox_diagonal()},
          {"warnings", rep.warnings}};
}

}  // namespace umbrella::design
