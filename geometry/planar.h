#pragma once
// 2-D geometry in the plane: convex hulls and minimum-area enclosing rectangles (the footprints of the
// gravity-aligned boxes fitted to point clouds).
#include <vector>

#include <Eigen/Core>

namespace wts {

// Convex hull by Andrew's monotone chain: counter-clockwise, no repeated or collinear vertices (1 or 2
// vertices for degenerate input, none for none).
std::vector<Eigen::Vector2d> ConvexHull2(std::vector<Eigen::Vector2d> points);

// Minimum-area enclosing rectangle (rotating calipers over the hull's edges): centre, half extents along the
// rectangle's axes, and angle of its first axis in [0, pi/2).
struct Rectangle2 {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Vector2d half_extents = Eigen::Vector2d::Zero();
  double angle = 0.0;  // rad, first axis = (cos, sin)
};
Rectangle2 MinAreaRectangle(const std::vector<Eigen::Vector2d>& points);

}  // namespace wts
