// aerom::integrators, the public header: Bezier trajectories and base-pose integration.
#pragma once
#include "aerom/integrators/base_pose.hpp"
#include "aerom/integrators/bezier.hpp"
