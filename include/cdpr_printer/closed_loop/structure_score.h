// The referee of the structure model: the measured height map at the end of a layer against
// the simulator's deposited powder at the same moment. Truth is read here to score, never to
// steer.
#ifndef CDPR_PRINTER_CLOSED_LOOP_STRUCTURE_SCORE_H
#define CDPR_PRINTER_CLOSED_LOOP_STRUCTURE_SCORE_H

#include <Eigen/Core>

#include <limits>
#include <vector>

#include "cdpr_printer/estimation/structure_height_map.h"
#include "cdpr_printer/sim/deposition.h"

#include <string>

namespace cdpr_printer
{
namespace closed_loop
{
/// The model's height at the centre of each powder cell the powder covers by more than the
/// threshold, compared with the powder there (a cell the model has never seen is not covered). NaN where there is nothing to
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
StructureScore scoreStructure(const estimation::StructureHeightMap& model, const sim::HeightMap& powder,
                              double min_powder_m = 0.001);

/// The powder as points: one per cell thicker than min_powder_m, at the cell's centre and the
/// powder's top (world frame, m): truth_NNN.pcd.
std::vector<Eigen::Vector3f> powderPoints(const sim::HeightMap& powder, double min_powder_m = 0.001);

}  // namespace closed_loop
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CLOSED_LOOP_STRUCTURE_SCORE_H
