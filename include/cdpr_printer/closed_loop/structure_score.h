// The referee of the structure model: the model's points of a layer against the simulator's
// deposited powder at the same moment. Truth is read here to score, never to steer.
#ifndef CDPR_PRINTER_CLOSED_LOOP_STRUCTURE_SCORE_H
#define CDPR_PRINTER_CLOSED_LOOP_STRUCTURE_SCORE_H

#include <Eigen/Core>

#include <limits>
#include <vector>

#include "cdpr_printer/sim/deposition.h"

namespace cdpr_printer
{
namespace closed_loop
{
/// The model as a height map on the powder map's own cells (the median z of the model's
/// points in each cell; a cell where the floor is seen has a height near 0), compared over
/// the cells the powder covers by more than the threshold. NaN where there is nothing to
/// measure (no covered cell, no covered cell the model has).
struct StructureScore
{
  long covered_cells = 0;  // cells of the powder map with powder above the threshold
  long seen_cells = 0;     // of those, cells the model has a height for
  double rms_m = std::numeric_limits<double>::quiet_NaN();         // model - powder, seen cells
  double peak_error_m = std::numeric_limits<double>::quiet_NaN();  // highest seen - highest powder
  double coverage = std::numeric_limits<double>::quiet_NaN();      // seen / covered
};

/// Allocates (once per layer): not for the 10 ms loop.
StructureScore scoreStructure(const std::vector<Eigen::Vector3f>& model_points_world,
                              const sim::HeightMap& powder, double min_powder_m = 0.001);

}  // namespace closed_loop
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CLOSED_LOOP_STRUCTURE_SCORE_H
