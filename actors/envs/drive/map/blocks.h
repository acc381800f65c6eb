#pragma once
// The PG block types (component/pgblock/*.py), each built on `socket` by a BlockBuilder with
// parameters from `rng`; each fills *block (roads, sockets, respawn roads). Overlaps are
// recorded in the builder.

#include "actors/envs/drive/map/block_builder.h"

namespace unthrottle::drive {

// Straight "S": the socket's lanes extended by U(40, 80) m.
void BuildStraight(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block);
// Curve "C": an arc of radius U(25, 60) m (rightmost lane), angle U(45, 135) degrees, either
// direction, then a straight of U(40, 80) m.
void BuildCurve(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block);
// InRampOnStraight "r" and OutRampOnStraight "R" (ramp.py): a merge or diverge lane on the
// right, acceleration/deceleration and extension lengths U(20, 40) m, ramp radius 40 m,
// angle 10 degrees.
void BuildInRamp(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block);
void BuildOutRamp(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block);
// StdInterSection "X" (t_type < 0) and StdTInterSection "T" (t_type in {0, 1, 2}: the right,
// straight or left arm removed) (intersection.py, t_intersection.py): 90 degrees, turning
// radius 10 m, exits 35 m, no lane-count change.
void BuildIntersection(BlockBuilder& b, const Socket& socket, Rng& rng, int t_type, Block* block);
// Roundabout "O" (roundabout.py): exit radius U(5, 15) m, inner radius U(15, 45) m, 60 degrees,
// 4 parts, 3 exits of 35 m.
void BuildRoundabout(BlockBuilder& b, const Socket& socket, Rng& rng, Block* block);

}  // namespace unthrottle::drive
