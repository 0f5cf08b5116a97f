// aerom::kinematics, the public header: robot model, URDF loading, free-floating kinematics.
#pragma once
#include "aerom/kinematics/geometry.hpp"
#include "aerom/kinematics/kinematics.hpp"
#include "aerom/kinematics/robot_model.hpp"
#include "aerom/kinematics/spatial.hpp"
#include "aerom/kinematics/units.hpp"
#include "aerom/kinematics/urdf.hpp"
