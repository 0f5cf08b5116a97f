#include "aerom/kinematics/urdf.hpp"

#include "format.hpp"
#include "aerom/kinematics/geometry.hpp"

#include <console_bridge/console.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

namespace aerom {
namespace {

// urdfdom reports parse errors through console_bridge; collect them so that the error we raise
// carries the parser's own reason instead of a line on stderr.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

// What urdfdom passes over without a word, checked on the XML first: an element the URDF allows
// once given twice (urdfdom takes the first), a repeated link or joint name, numbers that are not
// finite (urdfdom reads <mass value="abc"> as no mass on a fixed link), and a link that is the
// child of two joints (urdfdom links both, so the tree has a loop and the walk down it from the
// root never ended: a stack overflow over fixed joints, an ever-growing chain over revolute ones).
class UrdfPrescan {
 public:
  explicit UrdfPrescan(std::string source) : source_(std::move(source)) {}

  void run(const std::string& xml) {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
      throw RobotLoadError(source_ + ": not a valid URDF: not valid XML: " + (doc.ErrorStr() ? doc.ErrorStr() : "parse error"));
    const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
    if (!robot) throw RobotLoadError(source_ + ": not a valid URDF: no <robot> element");
    noPercentSigns(robot, "robot");
    std::set<std::string> links, joints;
    std::map<std::string, std::string> parent_joint;  // child link -> the joint it hangs from
    for (const auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
      const std::string where = "link '" + name(l) + "'";
      if (!links.insert(name(l)).second) fail(where, "the name is used twice");
      once(l, where, {"inertial"});
      if (const auto* in = l->FirstChildElement("inertial")) {
        once(in, where + ": inertial", {"mass", "origin", "inertia"});
        // Its sign is the builder's to judge (it knows fixed from moving links).
        if (const auto* m = in->FirstChildElement("mass")) number(m, "value", where + ": inertial: mass");
        if (const auto* i = in->FirstChildElement("inertia"))
          for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) number(i, a, where + ": inertial: inertia");
        if (const auto* o = in->FirstChildElement("origin")) vectorAttributes(o, where + ": inertial: origin");
      }
      for (const auto* v = l->FirstChildElement("visual"); v; v = v->NextSiblingElement("visual")) {
        once(v, where + ": visual", {"origin", "geometry", "material"});
        if (const auto* o = v->FirstChildElement("origin")) vectorAttributes(o, where + ": visual: origin");
        if (const auto* m = v->FirstChildElement("material")) colour(m, where + ": visual: material");
      }
      for (const auto* c = l->FirstChildElement("collision"); c; c = c->NextSiblingElement("collision")) {
        once(c, where + ": collision", {"origin", "geometry"});
        if (const auto* o = c->FirstChildElement("origin")) vectorAttributes(o, where + ": collision: origin");
      }
    }
    for (const auto* m = robot->FirstChildElement("material"); m; m = m->NextSiblingElement("material"))
      colour(m, "material '" + name(m) + "'");
    for (const auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
      const std::string where = "joint '" + name(j) + "'";
      if (!joints.insert(name(j)).second) fail(where, "the name is used twice");
      once(j, where, {"origin", "axis", "limit", "parent", "child"});
      if (const auto* c = j->FirstChildElement("child")) {
        const std::string child = attribute(c, "link");
        const auto [it, first] = parent_joint.emplace(child, name(j));
        if (!first)
          fail("link '" + child + "'", "the child of two joints, '" + it->second + "' and '" + name(j) +
                                           "': a URDF is a tree, each link hangs from at most one joint");
      }
      if (const auto* o = j->FirstChildElement("origin")) vectorAttributes(o, where + ": origin");
      if (const auto* a = j->FirstChildElement("axis")) vectorAttributes(a, where + ": axis");
      if (const auto* lim = j->FirstChildElement("limit"))
        for (const char* a : {"lower", "upper", "velocity", "effort"})
          if (lim->Attribute(a)) number(lim, a, where + ": limit");
    }
  }

 private:
  [[noreturn]] void fail(const std::string& where, const std::string& why) const {
    throw RobotLoadError(source_ + ": " + where + ": " + why);
  }
  // urdfdom 3.0 (Debian's) logs some rejected attribute values through console_bridge as the
  // printf format itself: a '%' in one (`<box size="0.6%0n6 ...">`, found by fuzz_urdf) made it
  // read or write through garbage pointers. No URDF attribute needs a '%'.
  void noPercentSigns(const tinyxml2::XMLElement* e, const std::string& where) const {
    for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next())
      if (std::strchr(a->Value(), '%'))
        fail(where + " <" + e->Name() + ">", std::string(a->Name()) + " '" + a->Value() +
                                                 "': contains '%', which no URDF value has (urdfdom would take it for a printf format)");
    for (const tinyxml2::XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      const char* n = c->Attribute("name");
      noPercentSigns(c, n && !std::strchr(n, '%') ? std::string(c->Name()) + " '" + n + "'" : where);
    }
  }
  static std::string name(const tinyxml2::XMLElement* e) { return e->Attribute("name") ? e->Attribute("name") : ""; }
  static std::string attribute(const tinyxml2::XMLElement* e, const char* a) {
    return e->Attribute(a) ? e->Attribute(a) : "";
  }
  void once(const tinyxml2::XMLElement* parent, const std::string& where, std::initializer_list<const char*> tags) const {
    for (const char* t : tags) {
      const auto* first = parent->FirstChildElement(t);
      if (first && first->NextSiblingElement(t)) fail(where, std::string("<") + t + "> given twice");
    }
  }
  // A number left as xacro wrote it (${...}, $(arg ...)) is named as such: the file is a template.
  static std::string xacroHint(const std::string& text) {
    return text.find("${") != std::string::npos || text.find("$(") != std::string::npos
               ? " (an unexpanded xacro expression: run xacro on the file first)"
               : "";
  }
  // A whole-string finite number (strtod over all of it; an underflow is the rounded value).
  double number(const tinyxml2::XMLElement* e, const char* a, const std::string& where) const {
    const std::string text = attribute(e, a);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (!e->Attribute(a)) fail(where, std::string(a) + " missing");
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
      fail(where, std::string(a) + " '" + text + "' is not a finite number" + xacroHint(text));
    return v;
  }
  // <color rgba>: four numbers in [0, 1], when given (urdfdom drops a bad one without a word).
  void colour(const tinyxml2::XMLElement* material, const std::string& where) const {
    const auto* c = material->FirstChildElement("color");
    if (!c || !c->Attribute("rgba")) return;
    std::istringstream in(c->Attribute("rgba"));
    std::string item;
    int count = 0;
    while (in >> item) {
      char* end = nullptr;
      const double v = std::strtod(item.c_str(), &end);
      if (end != item.c_str() + item.size() || !(v >= 0 && v <= 1)) count = -100;
      ++count;
    }
    if (count != 4)
      fail(where, std::string("color rgba '") + c->Attribute("rgba") + "': rgba must be 4 numbers in [0, 1]");
  }
  // xyz and rpy: three finite numbers each, when given.
  void vectorAttributes(const tinyxml2::XMLElement* e, const std::string& where) const {
    for (const char* a : {"xyz", "rpy"}) {
      if (!e->Attribute(a)) continue;
      std::istringstream in(e->Attribute(a));
      std::string item;
      int count = 0;
      while (in >> item) {
        char* end = nullptr;
        const double v = std::strtod(item.c_str(), &end);
        if (end != item.c_str() + item.size() || !std::isfinite(v))
          fail(where, std::string(a) + " '" + e->Attribute(a) + "': '" + item + "' is not a finite number" +
                          xacroHint(item));
        ++count;
      }
      if (count != 3) fail(where, std::string(a) + " '" + e->Attribute(a) + "': expected 3 numbers");
    }
  }
  std::string source_;
};

using detail::fmt;

Placement<double> toPlacement(const urdf::Pose& pose) {
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  Placement<double> T;
  T.R = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  T.t = Vec3<double>(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

bool finitePose(const urdf::Pose& p) {
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  for (double v : {p.position.x, p.position.y, p.position.z, x, y, z, w})
    if (!std::isfinite(v)) return false;
  return true;
}

bool finitePlacement(const Placement<double>& T) { return T.R.allFinite() && T.t.allFinite(); }

// Mass properties being merged into one rigid body, in that body's frame.
struct Aggregate {
  double mass = 0;
  Vec3<double> first_moment = Vec3<double>::Zero();
  // Inertia about the body-frame origin.
  Mat3<double> inertia_origin = Mat3<double>::Zero();

  void add(double m, const Vec3<double>& c, const Mat3<double>& I_com) {
    mass += m;
    first_moment += m * c;
    inertia_origin += I_com + m * (c.squaredNorm() * Mat3<double>::Identity() - c * c.transpose());
  }
  BodyInertia<double> body() const {
    BodyInertia<double> b;
    b.mass = mass;
    if (mass > 0) b.com = first_moment / mass;
    const Vec3<double>& c = b.com;
    b.inertia = inertia_origin - mass * (c.squaredNorm() * Mat3<double>::Identity() - c * c.transpose());
    return b;
  }
};

struct MovingJoint {
  urdf::JointConstSharedPtr joint;
  Placement<double> body_to_joint;  // in the frame of the body the joint hangs from
};

class Builder {
 public:
  Builder(std::string source, const RobotLoadOptions& opt) : src_(std::move(source)), opt_(opt) {}

  LoadedRobot build(const urdf::ModelInterface& urdf) {
    urdf_ = &urdf;
    for (const std::string& name : opt_.locked_joints) {
      if (!urdf.getJoint(name)) {
        std::string movable;  // the joints a lock could mean (urdfdom keeps them by name)
        for (const auto& [joint_name, joint] : urdf.joints_)
          if (joint->type != urdf::Joint::FIXED) movable += (movable.empty() ? "" : ", ") + joint_name;
        fail("locked joint '" + name + "'", "no joint of that name in the robot (its moving joints: " + movable + ")");
      }
      if (!locked_.insert(name).second) fail("locked joint '" + name + "'", "named twice");
    }
    LoadedRobot out;
    out.model.name = urdf.getName();
    urdf::LinkConstSharedPtr root = urdf.getRoot();
    if (!root) fail("robot", "has no root link");
    // A floating joint from a bare root link (a "world" with nothing else on it, as files written
    // for a simulator have) is the base's own six degrees of freedom, which aerom models itself:
    // its child is the base, and the joint's origin is no more than a starting pose (the case
    // file gives that). Locked, it is a fixed joint like any other, merging the root into the base.
    if (const urdf::JointConstSharedPtr j = rootFloatingJoint(*root); j && !locked(j->name)) {
      const std::string msg = "floating, from the bare root link '" + root->name +
                              "': the base's own freedom, which aerom models; the base is its child '" +
                              j->child_link_name + "' (the root and the joint's origin are dropped)";
      if (opt_.strict) fail("joint '" + j->name + "'", msg + " (--strict: remove the two, or lock the joint)");
      out.warnings.push_back(src_ + ": joint '" + j->name + "': " + msg);
      root = urdf.getLink(j->child_link_name);
      dropped_root_ = j->parent_link_name;
    }
    out.model.base_link = root->name;

    // Body 0: the root link and everything fixed to it.
    Aggregate base;
    std::vector<std::pair<std::string, Placement<double>>> frames;
    MovingJoint next = collect(root, Placement<double>::Identity(), 0, base, frames, out);
    BodyInertia<double> base_body = base.body();
    checkMerged(base_body, root->name);
    if (!(base_body.mass > 0))
      fail("link '" + root->name + "'", "mass: the base must have mass > 0 (got " + fmt(base_body.mass) + ")");
    // Frame B: the root frame moved to the base CoM.
    const Vec3<double> c0 = base_body.com;
    base_body.com.setZero();
    out.model.base = base_body;
    for (auto& f : frames) out.frames.push_back(f.first);
    next.body_to_joint.t -= c0;
    for (auto& v : out.visuals) v.placement.t -= c0;  // all of them the base's so far
    for (auto& c : out.collisions) c.placement.t -= c0;

    std::vector<std::pair<std::string, Placement<double>>> last_frames;
    std::vector<std::vector<std::pair<std::string, Placement<double>>>> body_frames;  // [b - 1]: body b's
    while (next.joint) {
      const urdf::Joint& j = *next.joint;
      RevoluteJoint<double> rj;
      rj.name = j.name;
      rj.child_link = j.child_link_name;
      rj.parent_to_joint = next.body_to_joint;
      Vec3<double> axis(j.axis.x, j.axis.y, j.axis.z);
      if (!axis.allFinite()) fail("joint '" + j.name + "'", "axis: not a finite vector");
      if (axis.norm() < 1e-12) fail("joint '" + j.name + "'", "axis: zero vector");
      rj.axis = axis.normalized();
      if (j.type == urdf::Joint::REVOLUTE) {
        if (!j.limits) fail("joint '" + j.name + "'", "limit: a revolute joint needs <limit>");
        rj.lower = j.limits->lower;
        rj.upper = j.limits->upper;
        if (!std::isfinite(rj.lower) || !std::isfinite(rj.upper)) fail("joint '" + j.name + "'", "limit: non-finite value");
        if (!(rj.lower < rj.upper))
          fail("joint '" + j.name + "'", "limit: lower (" + fmt(rj.lower) + ") must be below upper (" +
                                              fmt(rj.upper) + ")" +
                                              (rj.lower == rj.upper
                                                   ? ": a joint that cannot move is a fixed one (type fixed, or "
                                                     "lock_joints); a <limit> without lower or upper has them 0"
                                                   : ""));
      } else {  // continuous
        rj.lower = -std::numeric_limits<double>::infinity();
        rj.upper = std::numeric_limits<double>::infinity();
      }
      // The motor's ratings, a continuous joint's too (limits.qdot_max_deg_s and torque_max_Nm:
      // robot in a case file).
      if (j.limits) {
        rj.velocity_limit = j.limits->velocity;
        rj.effort_limit = j.limits->effort;
        if (!std::isfinite(rj.velocity_limit) || !(rj.velocity_limit >= 0))
          fail("joint '" + j.name + "'", "limit velocity: must be a finite number >= 0 (got " + fmt(rj.velocity_limit) + ")");
        if (!std::isfinite(rj.effort_limit) || !(rj.effort_limit >= 0))
          fail("joint '" + j.name + "'", "limit effort: must be a finite number >= 0 (got " + fmt(rj.effort_limit) + ")");
      }
      urdf::LinkConstSharedPtr child = urdf_->getLink(j.child_link_name);
      Aggregate agg;
      last_frames.clear();
      next = collect(child, Placement<double>::Identity(), out.model.nq() + 1, agg, last_frames, out);
      BodyInertia<double> body = agg.body();
      checkMerged(body, child->name);
      // A massless moving link (no <inertial>, or mass 0 over it and its fixed links) moves what
      // hangs from it and adds nothing: the momentum equations and the inverse dynamics take it as
      // it is (nothing divides by a link's mass). Inertia without mass is no rigid body.
      if (body.mass == 0 && body.inertia.isZero(0.0)) {
        const std::string msg = "link '" + child->name + "': massless (no <inertial>, or mass 0): it moves the links after it and adds no inertia";
        if (opt_.strict) fail("link '" + child->name + "'", "massless (--strict)");
        out.warnings.push_back(src_ + ": " + msg);
      } else if (!(body.mass > 0)) {
        fail("link '" + child->name + "'", "mass: a moving link must have mass > 0, or no inertia at all (got mass " +
                                               fmt(body.mass) + " with a non-zero inertia)");
      }
      out.model.joints.push_back(rj);
      out.model.links.push_back(body);
      for (auto& f : last_frames) out.frames.push_back(f.first);
      body_frames.push_back(last_frames);
    }
    if (out.model.joints.empty()) fail("robot", "no revolute joint: an AEROM needs at least one arm joint");
    // urdfdom finds the root among the links without a parent joint. Links that hang only from
    // each other (a loop apart from the tree) have one each, so it passes them over, and the walk
    // from the root never meets them: their mass would be left out without a word.
    if (out.frames.size() + (dropped_root_.empty() ? 0 : 1) != urdf.links_.size()) {
      const std::set<std::string> reached(out.frames.begin(), out.frames.end());
      for (const auto& [name, link] : urdf.links_)
        if (!reached.count(name) && name != dropped_root_)
          fail("link '" + name + "'", "not connected to the root link '" + root->name +
                                          "' by the joints (it is in, or hangs from, a loop of links apart from the tree)");
    }

    chooseEndEffector(out, frames, body_frames);
    // Each origin is finite, but composing those of consecutive fixed joints can overflow.
    for (const auto& j : out.model.joints)
      if (!finitePlacement(j.parent_to_joint))
        fail("joint '" + j.name + "'", "origin: composed with the fixed joints before it, not finite: a placement too large");
    if (!finitePlacement(out.model.link_to_end_effector))
      fail("end effector '" + out.model.end_effector_frame + "'",
           "composed over the fixed joints to it, its placement is not finite: a placement too large");
    checkScale(out.model);
    out.visuals = withStandIns(out.model, withCollisionShapesDrawn(out.model, std::move(out.visuals), out.collisions));
    out.collisions = withStandIns(out.model, std::move(out.collisions), /*base_box=*/false);
    out.warnings.insert(out.warnings.end(), unresolved_meshes_.begin(), unresolved_meshes_.end());
    return out;
  }

 private:
  const urdf::ModelInterface* urdf_ = nullptr;
  std::string dropped_root_;  // the bare root link above a floating joint, if any (rootFloatingJoint)

  // The floating joint of a root link with nothing else: no mass, no shapes, that joint its only
  // one. Null if the root is not such a link.
  static urdf::JointConstSharedPtr rootFloatingJoint(const urdf::Link& root) {
    if (root.child_joints.size() != 1 || root.child_joints[0]->type != urdf::Joint::FLOATING) return nullptr;
    if ((root.inertial && root.inertial->mass != 0) || !root.visual_array.empty() || !root.collision_array.empty())
      return nullptr;
    return root.child_joints[0];
  }

  [[noreturn]] void fail(const std::string& where, const std::string& why) const {
    throw RobotLoadError(src_ + ": " + where + ": " + why);
  }

  // Each link's own numbers are finite (checkInertial), but merging fixed links far apart can
  // overflow (a fixed joint 1e200 m out squares to inf in the parallel-axis term).
  void checkMerged(const BodyInertia<double>& body, const std::string& link) const {
    const char* part = !std::isfinite(body.mass)     ? "mass"
                       : !body.com.allFinite()         ? "CoM"
                       : !body.inertia.allFinite()     ? "inertia"
                                                       : nullptr;
    if (part)
      fail("link '" + link + "'", std::string("inertial: the ") + part +
                                      " merged over its fixed links is not finite: a placement or a value too large");
  }

  void checkScale(const RobotModel& m) const {
    const std::string problem = scaleProblem(m);
    if (!problem.empty()) fail("robot", problem);
  }

  void checkInertial(const urdf::Link& link, LoadedRobot& out) const {
    const auto& in = *link.inertial;
    const std::string where = "link '" + link.name + "'";
    for (double v : {in.mass, in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz})
      if (!std::isfinite(v)) fail(where, "inertial: non-finite value (NaN or inf)");
    if (!finitePose(in.origin)) fail(where, "inertial origin: non-finite value");
    if (in.mass < 0) fail(where, "mass: must be > 0 (got " + fmt(in.mass) + ")");
    if (in.mass == 0) return;  // a massless frame; a moving link is checked on its merged mass
    Mat3<double> I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Vec3<double> pm = principalMoments(I);
    if (!(pm(0) > 0))
      fail(where, "inertia: not positive definite (principal moments " + fmt(pm(0)) + ", " + fmt(pm(1)) +
                      ", " + fmt(pm(2)) + " kg m^2)");
    // Triangle inequality I1 + I2 >= I3, with a floating-point allowance on the sum.
    if (pm(0) + pm(1) < pm(2) * (1 - 1e-12)) {
      std::string msg = where + ": inertia breaks the triangle inequality: principal moments " + fmt(pm(0)) +
                        ", " + fmt(pm(1)) + ", " + fmt(pm(2)) + " kg m^2, " + fmt(pm(0)) + " + " + fmt(pm(1)) +
                        " < " + fmt(pm(2)) + " (Ixx=" + fmt(in.ixx) + " Iyy=" + fmt(in.iyy) + " Izz=" + fmt(in.izz) +
                        "); no rigid body has these";
      if (opt_.strict) throw RobotLoadError(src_ + ": " + msg + " (--strict)");
      out.warnings.push_back(src_ + ": " + msg);
    }
  }

  // Merge `link` (placed at T in the body frame) and its fixed descendants into `agg`; return the
  // one moving joint that continues the chain (null joint if none).
  MovingJoint collect(const urdf::LinkConstSharedPtr& link, const Placement<double>& T, int body, Aggregate& agg,
                      std::vector<std::pair<std::string, Placement<double>>>& frames, LoadedRobot& out) {
    frames.emplace_back(link->name, T);
    for (const auto& v : link->visual_array) out.visuals.push_back(visualShape(*link, *v, T, body));
    for (const auto& c : link->collision_array)
      out.collisions.push_back(geometryShape(*link, c->geometry, c->origin, T, body, "link '" + link->name + "': collision"));
    if (link->inertial) {
      checkInertial(*link, out);
      const auto& in = *link->inertial;
      Mat3<double> I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Placement<double> Tin = T * toPlacement(in.origin);
      agg.add(in.mass, Tin.t, Tin.R * I * Tin.R.transpose());
    }
    MovingJoint next;
    for (const auto& j : link->child_joints) {
      if (!finitePose(j->parent_to_joint_origin_transform))
        fail("joint '" + j->name + "'", "origin: non-finite value");
      const Placement<double> Tj = T * toPlacement(j->parent_to_joint_origin_transform);
      // A locked joint (RobotLoadOptions::locked_joints) is a fixed one at its zero position: its
      // origin alone places the child, of whatever type it is.
      if (j->type == urdf::Joint::FIXED || locked(j->name)) {
        MovingJoint sub = collect(urdf_->getLink(j->child_link_name), Tj, body, agg, frames, out);
        if (sub.joint) {
          if (next.joint) branching(link->name, next.joint->name, sub.joint->name);
          next = sub;
        }
      } else if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
        if (j->mimic)
          fail("joint '" + j->name + "'", "mimic: a joint that follows another is not a degree of freedom of its own; "
                                          "lock it (RobotLoadOptions::locked_joints, `lock_joints` in a case file)");
        if (next.joint) branching(link->name, next.joint->name, j->name);
        next = MovingJoint{j, Tj};
      } else {
        if (j->type == urdf::Joint::FLOATING)
          fail("joint '" + j->name + "'", "type: floating: the one floating joint aerom takes is the base's own, from a bare "
                                          "root link (no mass, no shapes, no other joint) to the base");
        fail("joint '" + j->name + "'", "type: only revolute, continuous and fixed joints are supported (a joint off "
                                        "the arm, such as a gripper finger's, can be locked: RobotLoadOptions::locked_joints, "
                                        "`lock_joints` in a case file)");
      }
    }
    return next;
  }

  // One URDF <visual> of `link` (placed at T in the frame of `body`) as a BodyShape.
  BodyShape visualShape(const urdf::Link& link, const urdf::Visual& v, const Placement<double>& T, int body) const {
    const std::string where = "link '" + link.name + "': visual";
    BodyShape s = geometryShape(link, v.geometry, v.origin, T, body, where);
    if (v.material) {
      const auto& c = v.material->color;
      const Eigen::Vector4d rgba(c.r, c.g, c.b, c.a);
      if (!(rgba.array() >= 0).all() || !(rgba.array() <= 1).all())
        fail(where, "material color: rgba must be 4 numbers in [0, 1]");
      // urdfdom leaves a material given by texture only at its cleared colour (0, 0, 0, 1).
      s.rgba = rgba;
    }
    return s;
  }

  // The geometry of one <visual> or <collision> of `link` (placed at T in the frame of `body`).
  BodyShape geometryShape(const urdf::Link& link, const urdf::GeometrySharedPtr& geometry, const urdf::Pose& origin,
                          const Placement<double>& T, int body, const std::string& where) const {
    if (!geometry) fail(where, "geometry: missing");
    if (!finitePose(origin)) fail(where, "origin: non-finite value");
    BodyShape s;
    s.body = body;
    s.link = link.name;
    s.placement = T * toPlacement(origin);
    const auto positive = [&](double x, const char* field) {
      if (!(x > 0) || !std::isfinite(x)) fail(where, std::string("geometry: ") + field + " must be finite and > 0 (got " + fmt(x) + ")");
      return x;
    };
    switch (geometry->type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(*geometry);
        s.kind = BodyShape::Kind::Box;
        s.size = Vec3<double>(positive(b.dim.x, "box size"), positive(b.dim.y, "box size"), positive(b.dim.z, "box size"));
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(*geometry);
        s.kind = BodyShape::Kind::Cylinder;
        s.radius = positive(c.radius, "cylinder radius");
        s.length = positive(c.length, "cylinder length");
        break;
      }
      case urdf::Geometry::SPHERE:
        s.kind = BodyShape::Kind::Sphere;
        s.radius = positive(static_cast<const urdf::Sphere&>(*geometry).radius, "sphere radius");
        break;
      case urdf::Geometry::MESH: {
        const auto& m = static_cast<const urdf::Mesh&>(*geometry);
        s.kind = BodyShape::Kind::Mesh;
        // A negative factor mirrors the mesh (URDFs draw left and right parts from one file so).
        const auto factor = [&](double x) {
          if (!(x != 0) || !std::isfinite(x))
            fail(where, "geometry: mesh scale must be finite and nonzero (negative mirrors) (got " + fmt(x) + ")");
          return x;
        };
        s.size = Vec3<double>(factor(m.scale.x), factor(m.scale.y), factor(m.scale.z));
        s.mesh = meshPath(m.filename, where);
        break;
      }
    }
    return s;
  }

  // A mesh file name as given (file://, package:// or a path relative to the URDF's folder), as a
  // path.
  std::string meshPath(std::string name, const std::string& where) const {
    if (name.empty()) fail(where, "mesh filename: empty");
    const std::string file_scheme = "file://", package_scheme = "package://";
    if (name.rfind(file_scheme, 0) == 0) name = name.substr(file_scheme.size());
    if (name.rfind(package_scheme, 0) == 0) return packagePath(name, name.substr(package_scheme.size()), where);
    if (name.find("://") != std::string::npos)
      fail(where, "mesh filename '" + name + "': only file paths (absolute, relative to the URDF, file:// or package://) are supported, not other URIs");
    const std::filesystem::path p(name);
    if (p.is_absolute()) return p.string();
    return (std::filesystem::path(src_).parent_path() / p).lexically_normal().string();
  }

  // package://PKG/REST as ROS resolves it, without ROS: the folder PKG found through
  // ROS_PACKAGE_PATH (':'-separated), each entry either that package's own folder (named PKG) or a
  // folder holding it (ENTRY/PKG), the first that exists; ROS's recursive crawl below the entries is
  // not done.
  std::string packagePath(const std::string& uri, const std::string& rest, const std::string& where) const {
    const auto slash = rest.find('/');
    const std::string package = rest.substr(0, slash), inside = slash == std::string::npos ? "" : rest.substr(slash + 1);
    if (package.empty() || inside.empty()) fail(where, "mesh filename '" + uri + "': expected package://PACKAGE/PATH");
    const char* env = std::getenv("ROS_PACKAGE_PATH");
    const std::string search = env ? env : "";
    for (size_t begin = 0; begin <= search.size();) {
      const size_t end = std::min(search.find(':', begin), search.size());
      const std::filesystem::path entry(search.substr(begin, end - begin));
      begin = end + 1;
      if (entry.empty()) continue;
      const std::filesystem::path folder = entry.filename() == package ? entry : entry / package;
      std::error_code ec;
      if (std::filesystem::is_directory(folder, ec)) return (folder / inside).lexically_normal().string();
    }
    // Not an error: the model (masses, joints) does not need the mesh. It is kept as the URI, which
    // no reader opens, so what does need it says so when it reads it (the distance checks of a case
    // with constraints.collision, the 3D views); until then this warning says why.
    const std::string msg = where + ": mesh filename '" + uri + "': package '" + package +
                            "' is in no folder of ROS_PACKAGE_PATH (" + (env ? "'" + search + "'" : std::string("unset")) +
                            "): set it to the folder holding the package, or give the mesh as a file path; "
                            "the mesh is not read (a plan with collision constraints or a 3D view needs it)";
    if (opt_.strict) throw RobotLoadError(src_ + ": " + msg + " (--strict)");
    unresolved_meshes_.push_back(src_ + ": " + msg);
    return uri;
  }

  bool locked(const std::string& joint) const { return locked_.count(joint) > 0; }

  [[noreturn]] void branching(const std::string& link, const std::string& a, const std::string& b) const {
    fail("link '" + link + "'", "branching tree: moving joints '" + a + "' and '" + b +
                                    "' both continue the chain; aerom needs one serial arm: lock the joints off "
                                    "the arm, such as rotors' and fingers' (RobotLoadOptions::locked_joints, "
                                    "`lock_joints` in a case file, `--lock` on the command line)");
  }

  // The end effector: a moving link or a frame fixed to one (body b), T_B,e = T_B,b * offset.
  void chooseEndEffector(LoadedRobot& out, const std::vector<std::pair<std::string, Placement<double>>>& base_frames,
                         const std::vector<std::vector<std::pair<std::string, Placement<double>>>>& body_frames) {
    RobotModel& m = out.model;
    const int n = m.nq();
    if (!opt_.end_effector.empty()) {
      for (int b = 1; b <= n; ++b)
        for (const auto& f : body_frames[static_cast<size_t>(b - 1)])
          if (f.first == opt_.end_effector) {
            m.link_to_end_effector = f.second;
            m.end_effector_frame = f.first;
            m.end_effector_body = b;
            return;
          }
      for (const auto& f : base_frames)
        if (f.first == opt_.end_effector)
          fail("end effector '" + opt_.end_effector + "'", "fixed to the base: no joint moves it");
      std::string names;  // the choices, in the chain's order (a mistyped name is one of them)
      for (const auto& frames : body_frames)
        for (const auto& f : frames) names += (names.empty() ? "" : ", ") + f.first;
      fail("end effector '" + opt_.end_effector + "'",
           "no link or frame of that name (a moving link or a frame fixed to one: " + names + ")");
    }
    // Default: the leaf of the fixed chain on the last link, i.e. the last frame recorded (collect
    // is depth-first, so the last entry is a leaf); the link itself when it has no fixed child.
    m.link_to_end_effector = body_frames.back().back().second;
    m.end_effector_frame = body_frames.back().back().first;
    m.end_effector_body = n;
  }

  std::string src_;
  RobotLoadOptions opt_;
  mutable std::vector<std::string> unresolved_meshes_;  // warnings: package:// meshes found in no package folder
  std::set<std::string> locked_;  // opt_.locked_joints, checked
};

}  // namespace

LoadedRobot loadRobotUrdfString(const std::string& xml, const std::string& source_name,
                                const RobotLoadOptions& options) {
  UrdfPrescan(source_name).run(xml);
  CollectingHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    throw RobotLoadError(source_name + ": not a valid URDF: " + e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    throw RobotLoadError(source_name + ": not a valid URDF: " +
                         (handler.messages.empty() ? std::string("parser rejected it") : handler.messages));
  }
  return Builder(source_name, options).build(*model);
}

LoadedRobot loadRobotUrdfFile(const std::string& path, const RobotLoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotLoadError(path + ": cannot open robot file: " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  return loadRobotUrdfString(ss.str(), path, options);
}

}  // namespace aerom
