// Signed distances with FCL 0.7 (see aerom/collision.hpp).
#include "aerom/collision.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <functional>
#include <map>
#include <stdexcept>

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/convex.h>
#include <libqhullcpp/Qhull.h>
#include <libqhullcpp/QhullError.h>
#include <libqhullcpp/QhullFacetList.h>
#include <libqhullcpp/QhullVertexSet.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/narrowphase/detail/convexity_based_algorithm/minkowski_diff.h>

namespace aerom {

struct CollisionModel::Geometry {
  std::shared_ptr<fcl::CollisionGeometryd> shape;
  double bounding_radius = 0;  // about the shape's placement origin
  // A capsule that contains the shape (its axis along `capsule_axis` of the shape frame): a
  // tighter bound than the sphere for long shapes, by FCL's closed form. Null for a sphere or mesh.
  std::shared_ptr<fcl::Capsuled> capsule;
  Mat3<double> capsule_axes = Mat3<double>::Identity();  // capsule frame in the shape frame
};

namespace {

std::string bodyName(const RobotModel& model, int body) {
  return body == 0 ? model.base_link : model.joints[body - 1].child_link;
}

// A mesh file's scene (any format Assimp reads: STL, OBJ, COLLADA, ...) as ROS reads it. A
// COLLADA file's <up_axis> is not applied: Assimp would turn a Z_UP file (what Blender and CAD
// exporters write) by -90 deg about x to make y up, and ROS takes mesh coordinates as they are
// (RViz drops that rotation, MoveIt's geometric_shapes clears it); its <unit> still scales.
const aiScene* importMesh(Assimp::Importer& importer, const std::string& path, unsigned flags, const std::string& where) {
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode) throw std::invalid_argument(where + ": mesh '" + path + "': " + importer.GetErrorString());
  return scene;
}

// Calls f(mesh, T) for every mesh of the scene, T its node's transform composed down from the root
// (the node transforms ROS's viewers apply).
void forEachMesh(const aiScene& scene, const std::function<void(const aiMesh&, const aiMatrix4x4&)>& f) {
  const std::function<void(const aiNode*, const aiMatrix4x4&)> walk = [&](const aiNode* node, const aiMatrix4x4& parent) {
    const aiMatrix4x4 T = parent * node->mTransformation;
    for (unsigned m = 0; m < node->mNumMeshes; ++m) f(*scene.mMeshes[node->mMeshes[m]], T);
    for (unsigned c = 0; c < node->mNumChildren; ++c) walk(node->mChildren[c], T);
  };
  walk(scene.mRootNode, aiMatrix4x4());
}

Vec3<double> scaled(const aiVector3D& p, const Vec3<double>& scale) {
  return Vec3<double>(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
}

// Every vertex of a mesh file, times the URDF scale: in the shape frame.
std::vector<Vec3<double>> meshVertices(const BodyShape& s, const std::string& where) {
  Assimp::Importer importer;
  const aiScene* scene = importMesh(importer, s.mesh, aiProcess_JoinIdenticalVertices, where);
  std::vector<Vec3<double>> out;
  forEachMesh(*scene, [&](const aiMesh& mesh, const aiMatrix4x4& T) {
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) out.push_back(scaled(T * mesh.mVertices[v], s.size));
  });
  for (const auto& v : out)
    if (!v.allFinite()) throw std::invalid_argument(where + ": mesh '" + s.mesh + "': a vertex is not finite");
  if (out.size() < 4) throw std::invalid_argument(where + ": mesh '" + s.mesh + "': fewer than 4 vertices");
  return out;
}

// The convex hull of a mesh's vertices (Qhull, triangulated) as FCL's Convex: its vertices and
// its triangles, counter-clockwise seen from outside as fcl::Convex requires.
std::shared_ptr<fcl::Convexd> meshHull(const BodyShape& s, const std::string& where, double* bounding_radius) {
  const std::vector<Vec3<double>> points = meshVertices(s, where);
  std::vector<double> coordinates;
  for (const auto& p : points) coordinates.insert(coordinates.end(), {p.x(), p.y(), p.z()});
  orgQhull::Qhull hull;
  try {
    hull.runQhull("", 3, static_cast<int>(points.size()), coordinates.data(), "Qt");
  } catch (const orgQhull::QhullError& e) {
    throw std::invalid_argument(where + ": mesh '" + s.mesh + "': no convex hull (a flat or degenerate mesh?): " + e.what());
  }
  auto vertices = std::make_shared<std::vector<fcl::Vector3d>>();
  auto faces = std::make_shared<std::vector<int>>();
  std::map<int, int> index;  // Qhull point id -> hull vertex
  const auto vertexOf = [&](const orgQhull::QhullVertex& v) {
    const int id = v.point().id();
    const auto [it, added] = index.emplace(id, static_cast<int>(vertices->size()));
    if (added) vertices->push_back(points[id]);
    return it->second;
  };
  int count = 0;
  for (const orgQhull::QhullFacet& f : hull.facetList()) {
    std::vector<int> tri;
    for (const orgQhull::QhullVertex& v : f.vertices()) tri.push_back(vertexOf(v));
    if (tri.size() != 3) throw std::invalid_argument(where + ": mesh '" + s.mesh + "': a hull facet is not a triangle");
    const Vec3<double> outward(f.hyperplane().coordinates()[0], f.hyperplane().coordinates()[1], f.hyperplane().coordinates()[2]);
    const Vec3<double> n = ((*vertices)[tri[1]] - (*vertices)[tri[0]]).cross((*vertices)[tri[2]] - (*vertices)[tri[0]]);
    if (n.dot(outward) < 0) std::swap(tri[1], tri[2]);
    faces->insert(faces->end(), {3, tri[0], tri[1], tri[2]});
    ++count;
  }
  *bounding_radius = 0;
  for (const auto& v : *vertices) *bounding_radius = std::max(*bounding_radius, v.norm());
  if (!(*bounding_radius <= kMaxShapeSize))
    throw std::invalid_argument(where + ": mesh '" + s.mesh + "': reaches beyond 1e4 m from its origin (scale?)");
  return std::make_shared<fcl::Convexd>(vertices, count, faces, true);
}

std::shared_ptr<const CollisionModel::Geometry> makeGeometry(const BodyShape& s, const std::string& where) {
  const auto positive = [&](double x, const char* field) {
    if (!(x >= kMinShapeSize && x <= kMaxShapeSize))
      throw std::invalid_argument(where + ": " + field + " must be in [1e-6, 1e4] m (got " + std::to_string(x) + ")");
    return x;
  };
  auto g = std::make_shared<CollisionModel::Geometry>();
  switch (s.kind) {
    case BodyShape::Kind::Box: {
      g->shape = std::make_shared<fcl::Boxd>(positive(s.size.x(), "box size"), positive(s.size.y(), "box size"),
                                             positive(s.size.z(), "box size"));
      g->bounding_radius = 0.5 * s.size.norm();
      // Along the longest edge: radius the half-diagonal across it, length that edge.
      int k = 0;
      s.size.maxCoeff(&k);
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      g->capsule = std::make_shared<fcl::Capsuled>(0.5 * std::hypot(s.size[i], s.size[j]), s.size[k]);
      g->capsule_axes.col(0) = Vec3<double>::Unit(i);
      g->capsule_axes.col(1) = Vec3<double>::Unit(j);
      g->capsule_axes.col(2) = Vec3<double>::Unit(k);
      break;
    }
    case BodyShape::Kind::Cylinder:
      g->shape = std::make_shared<fcl::Cylinderd>(positive(s.radius, "cylinder radius"), positive(s.length, "cylinder length"));
      g->bounding_radius = std::hypot(s.radius, 0.5 * s.length);
      g->capsule = std::make_shared<fcl::Capsuled>(s.radius, s.length);
      break;
    case BodyShape::Kind::Capsule:
      g->shape = std::make_shared<fcl::Capsuled>(positive(s.radius, "capsule radius"), positive(s.length, "capsule length"));
      g->bounding_radius = s.radius + 0.5 * s.length;
      g->capsule = std::static_pointer_cast<fcl::Capsuled>(g->shape);
      break;
    case BodyShape::Kind::Sphere:
      g->shape = std::make_shared<fcl::Sphered>(positive(s.radius, "sphere radius"));
      g->bounding_radius = s.radius;
      break;
    case BodyShape::Kind::Mesh:
      g->shape = meshHull(s, where, &g->bounding_radius);
      break;
  }
  return g;
}

fcl::Transform3d toFcl(const Placement<double>& T) {
  fcl::Transform3d out = fcl::Transform3d::Identity();
  out.linear() = T.R;
  out.translation() = T.t;
  return out;
}

// Max over shape s (placed at T) of n . x, at the support point FCL's GJK uses (n a unit vector in
// the frame of T).
Vec3<double> supportPoint(const fcl::CollisionGeometryd& shape, const fcl::Transform3d& T, const Vec3<double>& n) {
  const Vec3<double> local = T.linear().transpose() * n;
  return T * fcl::detail::getSupport<double>(static_cast<const fcl::ShapeBased*>(&shape), local);
}

// The gap between a and b along the unit direction n from a towards b: min over b of n . x minus
// max over a of n . x. A lower bound of their distance for every n (the slab between the two
// support planes separates them), equal to it at the true normal.
double slabGap(const fcl::CollisionGeometryd& a, const fcl::Transform3d& fa, const fcl::CollisionGeometryd& b,
               const fcl::Transform3d& fb, const Vec3<double>& n) {
  return n.dot(supportPoint(b, fb, -n)) - n.dot(supportPoint(a, fa, n));
}

// A distance GJK found for two separated shapes, with its certificate: `distance` is |p_b - p_a| for
// points on the shapes as given (for a query on a turned b, its point carried back onto b) and `gap`
// the slab lower bound along their normal, so the true distance lies in [gap, distance].
struct GjkDistance {
  bool apart = false;
  double distance = 0, gap = -std::numeric_limits<double>::infinity();
  Vec3<double> point_a, point_b, normal;
};

GjkDistance gjkDistance(const fcl::CollisionGeometryd& a, const fcl::Transform3d& fa, const fcl::CollisionGeometryd& b,
                        const fcl::Transform3d& fb, const fcl::Transform3d& fb_query, fcl::GJKSolverType solver,
                        bool certify = true) {
  fcl::DistanceRequestd request;
  request.enable_nearest_points = true;
  request.gjk_solver_type = solver;
  request.distance_tolerance = 1e-10;  // m: GJK's convergence, far below any margin
  fcl::DistanceResultd result;
  fcl::distance(&a, fa, &b, fb_query, request, result);
  GjkDistance d;
  if (!(result.min_distance > 0) || !std::isfinite(result.min_distance)) return d;
  const bool turned = &fb_query != &fb;
  d.point_a = result.nearest_points[0];
  d.point_b = turned ? fb * (fb_query.inverse() * result.nearest_points[1]) : result.nearest_points[1];  // b as given
  const Vec3<double> ab = d.point_b - d.point_a;
  if (!(ab.norm() > 0)) return d;
  d.apart = true;
  d.distance = turned ? ab.norm() : result.min_distance;
  d.normal = ab / ab.norm();
  if (certify) d.gap = slabGap(a, fa, b, fb, d.normal);
  return d;
}

// The distance of two separated shapes, certified: GJK stops at a point whose distance may exceed
// the true one, and FCL 0.7 with libccd does so by up to metres where faces are parallel: two axis-
// aligned boxes 3 m apart along y measure 3.1623 m (FCL issue 508), coaxial cylinders end to end
// sqrt(d^2 + (r_a + r_b)^2). A result counts only where the slab lower bound along its normal comes
// within kDistanceCertificate of it. Else the same query is asked of FCL's other GJK solver
// (GST_INDEP, which has failures of its own elsewhere), then of both with b turned by 1e-7 rad,
// which breaks the alignment; the first certified answer is taken. If none certifies, the largest
// lower bound is returned: conservative for every margin check. How often each is needed:
// build/bench/bench_fcl_certificate (docs/collision.md).
constexpr double kDistanceCertificate = 1e-8;  // m: GJK's own scatter on curved shapes is ~1e-9

// The pairs FCL 0.7's libccd solver measures in closed form, not by GJK: a sphere with a sphere, a
// box, a capsule or a cylinder, and two capsules (gjk_solver_libccd-inl.h). They need no certificate.
bool closedForm(const fcl::CollisionGeometryd& a, const fcl::CollisionGeometryd& b) {
  const fcl::NODE_TYPE ta = a.getNodeType(), tb = b.getNodeType();
  const auto curvedOrBox = [](fcl::NODE_TYPE t) {
    return t == fcl::GEOM_SPHERE || t == fcl::GEOM_BOX || t == fcl::GEOM_CAPSULE || t == fcl::GEOM_CYLINDER;
  };
  return (ta == fcl::GEOM_SPHERE && curvedOrBox(tb)) || (tb == fcl::GEOM_SPHERE && curvedOrBox(ta)) ||
         (ta == fcl::GEOM_CAPSULE && tb == fcl::GEOM_CAPSULE);
}

GjkDistance certifiedDistance(const fcl::CollisionGeometryd& a, const fcl::Transform3d& fa,
                              const fcl::CollisionGeometryd& b, const fcl::Transform3d& fb) {
  if (closedForm(a, b)) {
    GjkDistance d = gjkDistance(a, fa, b, fb, fb, fcl::GST_LIBCCD, /*certify=*/false);
    d.gap = d.distance;
    return d;
  }
  fcl::Transform3d turned = fb;  // set before the first query that needs it (most never do)
  GjkDistance best;
  for (int attempt = 0; attempt < 4; ++attempt) {
    const bool perturbed = attempt >= 2;
    if (attempt == 2) {
      static const Mat3<double> kTurn = Eigen::AngleAxisd(1e-7, Vec3<double>(0.48, 0.6, 0.64)).toRotationMatrix();
      turned.linear() = fb.linear() * kTurn;
    }
    const GjkDistance d =
        gjkDistance(a, fa, b, fb, perturbed ? turned : fb, attempt % 2 == 0 ? fcl::GST_LIBCCD : fcl::GST_INDEP);
    if (!d.apart) {
      if (attempt == 0) return d;  // overlapping or touching: fclDistance asks FCL's collision query
      continue;
    }
    if (d.distance - d.gap <= kDistanceCertificate) return d;
    if (!best.apart || d.gap > best.gap) best = d;
  }
  if (best.apart) best.distance = best.gap;
  return best;
}

// The signed distance of two placed shapes, in the frame both placements are given in. FCL 0.7's
// own signed-distance query (GJK then libccd's EPA for every pair) can abort on an assertion in
// EPA for overlapping boxes and cylinders, and its witness points are only as good as GJK's
// tolerance; so the gap comes from the unsigned query (closed forms for sphere-sphere,
// sphere-box, sphere-capsule, sphere-cylinder and capsule-capsule, GJK otherwise, certified above)
// and an overlap from the collision query's contact (closed forms, ODE's box-box, libccd's MPR
// otherwise).
PairDistance fclDistance(const CollisionModel::Geometry& a, const Placement<double>& Ta,
                         const CollisionModel::Geometry& b, const Placement<double>& Tb) {
  const fcl::Transform3d fa = toFcl(Ta), fb = toFcl(Tb);
  const GjkDistance apart = certifiedDistance(*a.shape, fa, *b.shape, fb);
  PairDistance d;
  if (apart.apart && apart.distance > 0) {
    d.distance = apart.distance;
    d.point_a = apart.point_a;
    d.point_b = apart.point_b;
    d.normal = apart.normal;
    return d;
  }
  fcl::CollisionRequestd contact_request(1, true);
  contact_request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::CollisionResultd contact;
  fcl::collide(a.shape.get(), fa, b.shape.get(), fb, contact_request, contact);
  d.distance = 0;  // touching: the unsigned query's 0 with no overlap found
  if (contact.numContacts() > 0) {
    const fcl::Contactd& c = contact.getContact(0);
    d.distance = -c.penetration_depth;
    d.point_a = d.point_b = c.pos;
    d.normal = c.normal.normalized();  // FCL: from the first shape towards the second
  }
  return d;
}

// A lower bound of the distance from the shapes' enclosing capsules (a sphere: itself; a mesh: its
// hull, certified as above), by FCL's closed forms; -inf where they overlap (the shapes may then
// overlap by any depth).
double capsuleBound(const CollisionModel::Geometry& a, const Placement<double>& Ta, const CollisionModel::Geometry& b,
                    const Placement<double>& Tb) {
  const auto enclosing = [](const CollisionModel::Geometry& g, const Placement<double>& T) {
    return std::make_pair(g.capsule ? static_cast<const fcl::CollisionGeometryd*>(g.capsule.get()) : g.shape.get(),
                          toFcl(Placement<double>{T.R * g.capsule_axes, T.t}));
  };
  const auto [sa, fa] = enclosing(a, Ta);
  const auto [sb, fb] = enclosing(b, Tb);
  const GjkDistance d = certifiedDistance(*sa, fa, *sb, fb);  // within kDistanceCertificate above the true one
  return d.apart && d.distance > 0 ? d.distance : -std::numeric_limits<double>::infinity();
}

}  // namespace

std::vector<std::array<Vec3<double>, 3>> readMeshTriangles(const std::string& path, const Vec3<double>& scale) {
  const std::string where = "mesh '" + path + "'";
  if (!scale.allFinite() || !(scale.array() != 0).all())
    throw std::invalid_argument(where + ": scale must be 3 finite nonzero numbers");
  // A mirroring scale (an odd number of negative factors) turns the triangles inside out: their
  // order is swapped back so that they still wind counter-clockwise seen from outside.
  const bool mirrored = scale.prod() < 0;
  Assimp::Importer importer;
  const aiScene* scene = importMesh(importer, path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices, "readMeshTriangles");
  std::vector<std::array<Vec3<double>, 3>> out;
  forEachMesh(*scene, [&](const aiMesh& mesh, const aiMatrix4x4& T) {
    for (unsigned k = 0; k < mesh.mNumFaces; ++k) {
      const aiFace& face = mesh.mFaces[k];
      if (face.mNumIndices != 3) continue;  // points and lines draw nothing
      std::array<Vec3<double>, 3> tri;
      for (int c = 0; c < 3; ++c) tri[c] = scaled(T * mesh.mVertices[face.mIndices[c]], scale);
      if (mirrored) std::swap(tri[1], tri[2]);
      out.push_back(tri);
    }
  });
  for (const auto& tri : out)
    for (const auto& v : tri)
      if (!v.allFinite()) throw std::invalid_argument(where + ": a vertex is not finite");
  if (out.empty()) throw std::invalid_argument(where + ": no triangles");
  return out;
}

CollisionModel::CollisionModel(const RobotModel& model, std::vector<BodyShape> shapes, std::vector<Obstacle> obstacles)
    : shapes_(std::move(shapes)), obstacles_(std::move(obstacles)) {
  const int n = model.nq();
  std::vector<std::string> label(shapes_.size());
  std::vector<int> per_body(n + 1, 0);
  for (size_t i = 0; i < shapes_.size(); ++i) {
    const BodyShape& s = shapes_[i];
    if (s.body < 0 || s.body > n)
      throw std::invalid_argument("collision shape " + std::to_string(i) + ": body " + std::to_string(s.body) +
                                  " is not one of the robot's 0.." + std::to_string(n));
    const std::string owner = s.link.empty() ? bodyName(model, s.body) : s.link;
    label[i] = owner + ":" + shapeKindName(s.kind) + "#" + std::to_string(per_body[s.body]++);
    geometries_.push_back(makeGeometry(s, "collision shape '" + label[i] + "'"));
  }
  for (const Obstacle& o : obstacles_)
    geometries_.push_back(makeGeometry(o.shape, "obstacle '" + o.name + "'"));
  for (size_t i = 0; i < shapes_.size(); ++i)
    for (size_t j = i + 1; j < shapes_.size(); ++j) {
      int a = static_cast<int>(i), b = static_cast<int>(j);
      if (std::abs(shapes_[a].body - shapes_[b].body) < 2) continue;  // same or adjacent bodies
      if (shapes_[a].body > shapes_[b].body) std::swap(a, b);          // the body nearer the base first
      pairs_.push_back({a, b, false, shapes_[a].body, shapes_[b].body, label[a] + " / " + label[b]});
    }
  for (size_t i = 0; i < shapes_.size(); ++i)
    for (size_t k = 0; k < obstacles_.size(); ++k)
      pairs_.push_back({static_cast<int>(i), static_cast<int>(k), true, shapes_[i].body, -1,
                        label[i] + " / obstacle '" + obstacles_[k].name + "'"});
  groupPairs();
}

void CollisionModel::groupPairs() {
  // A sphere about the bounding spheres of the given shapes: centered on their bounding box.
  const auto enclose = [&](const std::vector<int>& geometry_indices, const std::vector<Vec3<double>>& centers,
                           Vec3<double>& center, double& radius) {
    Vec3<double> lo = Vec3<double>::Constant(HUGE_VAL), hi = Vec3<double>::Constant(-HUGE_VAL);
    for (size_t i = 0; i < centers.size(); ++i) {
      const double r = geometries_[geometry_indices[i]]->bounding_radius;
      lo = lo.cwiseMin(centers[i] - Vec3<double>::Constant(r));
      hi = hi.cwiseMax(centers[i] + Vec3<double>::Constant(r));
    }
    center = 0.5 * (lo + hi);
    radius = 0;
    for (size_t i = 0; i < centers.size(); ++i)
      radius = std::max(radius, (centers[i] - center).norm() + geometries_[geometry_indices[i]]->bounding_radius);
  };
  groups_.clear();
  std::map<std::pair<int, int>, size_t> index;  // (body a, body b or -1 - obstacle) -> group
  for (size_t k = 0; k < pairs_.size(); ++k) {
    const CollisionPair& p = pairs_[k];
    const std::pair<int, int> key{p.body_a, p.obstacle ? -1 - p.shape_b : p.body_b};
    const auto [it, added] = index.emplace(key, groups_.size());
    if (added) {
      PairGroup g;
      g.body_a = p.body_a;
      g.body_b = p.obstacle ? -1 : p.body_b;
      groups_.push_back(g);
    }
    groups_[it->second].pairs.push_back(static_cast<int>(k));
  }
  for (PairGroup& g : groups_) {
    std::vector<int> a_geometry, b_geometry;
    std::vector<Vec3<double>> a_centers, b_centers;
    for (size_t i = 0; i < shapes_.size(); ++i) {
      if (shapes_[i].body == g.body_a) {
        a_geometry.push_back(static_cast<int>(i));
        a_centers.push_back(shapes_[i].placement.t);
      }
      if (g.body_b >= 0 && shapes_[i].body == g.body_b) {
        b_geometry.push_back(static_cast<int>(i));
        b_centers.push_back(shapes_[i].placement.t);
      }
    }
    if (g.body_b < 0) {  // one obstacle: its own sphere, in the inertial frame
      const int k = pairs_[g.pairs.front()].shape_b;
      b_geometry.push_back(static_cast<int>(shapes_.size()) + k);
      b_centers.push_back(obstacles_[k].shape.placement.t);
    }
    enclose(a_geometry, a_centers, g.center_a, g.radius_a);
    enclose(b_geometry, b_centers, g.center_b, g.radius_b);
  }
}

bool CollisionModel::hasObstaclePairs() const {
  for (const auto& p : pairs_)
    if (p.obstacle) return true;
  return false;
}

CollisionModel CollisionModel::restricted(const std::vector<bool>& keep) const {
  if (keep.size() != pairs_.size())
    throw std::invalid_argument("CollisionModel::restricted: one entry per pair expected");
  CollisionModel out = *this;
  out.pairs_.clear();
  for (size_t i = 0; i < pairs_.size(); ++i)
    if (keep[i]) out.pairs_.push_back(pairs_[i]);
  out.groupPairs();
  return out;
}

CollisionData::CollisionData(const RobotModel& model, const CollisionModel& collision)
    : kinematics(model), shape_in_base(collision.shapes().size()), pairs(collision.pairs().size()),
      culled(collision.pairs().size(), 0) {}

void computeDistances(const RobotModel& model, const CollisionModel& collision, CollisionData& data,
                      const VecX<double>& q, const Placement<double>& base_pose, double exact_below,
                      const std::vector<int>* only, DistanceAnchors* anchors) {
  if (data.shape_in_base.size() != collision.shapes().size() || data.pairs.size() != collision.pairs().size())
    throw std::invalid_argument("computeDistances: the data was not built for this collision model");
  // FCL's GJK asserts (aborts) on non-finite placements: the distances are NaN instead.
  const bool finite = q.allFinite() && base_pose.R.allFinite() && base_pose.t.allFinite();
  const auto& shapes = collision.shapes();
  if (finite) {
    bodyPlacements(model, data.kinematics, q);
    for (size_t i = 0; i < shapes.size(); ++i)
      data.shape_in_base[i] = data.kinematics.link[shapes[i].body] * shapes[i].placement;
  }
  const auto& geometry = collision.geometries();
  const size_t robot_shapes = shapes.size();
  const size_t count = only ? only->size() : collision.pairs().size();
  if (anchors && only) throw std::invalid_argument("computeDistances: anchors need every pair (no `only`)");
  const double kNone = -std::numeric_limits<double>::infinity();
  const bool anchored = anchors && finite && anchors->lower.size() == collision.pairs().size() &&
                        anchors->shapes.size() == shapes.size() && std::isfinite(exact_below);
  if (anchors && anchors->lower.size() != collision.pairs().size()) anchors->lower.assign(collision.pairs().size(), kNone);
  // How far any point of a shape within radius r of its placement origin moves from `from` to `to`.
  const auto moved = [](const Placement<double>& from, const Placement<double>& to, double r) {
    return (to.t - from.t).norm() + r * (to.R - from.R).norm();
  };
  // Every pair: the two bodies' pairs together first, by the spheres about each body's shapes.
  const bool by_group = !only && finite && std::isfinite(exact_below);
  if (by_group) {
    data.culled.assign(collision.pairs().size(), 0);
    const Placement<double> inertial_to_base = base_pose.inverse();
    for (const CollisionModel::PairGroup& g : collision.pairGroups()) {
      const Vec3<double> a = data.kinematics.link[g.body_a].act(g.center_a);  // in B
      const Vec3<double> b = g.body_b < 0 ? inertial_to_base.act(g.center_b) : data.kinematics.link[g.body_b].act(g.center_b);
      const double bound = (a - b).norm() - g.radius_a - g.radius_b;
      if (!(bound > exact_below)) continue;
      for (int k : g.pairs) {
        data.pairs[k] = PairDistance{};
        data.pairs[k].distance = bound;
        data.pairs[k].bound_only = true;
        data.culled[k] = 1;
        if (anchors) anchors->lower[k] = bound;
      }
    }
  }
  for (size_t i = 0; i < count; ++i) {
    const size_t k = only ? static_cast<size_t>((*only)[i]) : i;
    if (k >= collision.pairs().size()) throw std::invalid_argument("computeDistances: no pair " + std::to_string(k));
    if (by_group && data.culled[k]) continue;
    if (!finite) {
      data.pairs[k] = PairDistance{};
      data.pairs[k].distance = std::numeric_limits<double>::quiet_NaN();
      data.pairs[k].bound_only = true;
      if (anchors) anchors->lower[k] = kNone;
      continue;
    }
    const CollisionPair& p = collision.pairs()[k];
    const CollisionModel::Geometry& ga = *geometry[p.shape_a];
    const CollisionModel::Geometry& gb = *geometry[p.obstacle ? robot_shapes + p.shape_b : p.shape_b];
    const Placement<double> Ta = p.obstacle ? base_pose * data.shape_in_base[p.shape_a] : data.shape_in_base[p.shape_a];
    const Placement<double>& Tb =
        p.obstacle ? collision.obstacles()[p.shape_b].shape.placement : data.shape_in_base[p.shape_b];
    double bound = (Ta.t - Tb.t).norm() - ga.bounding_radius - gb.bounding_radius;
    if (anchored && anchors->lower[k] > kNone && bound <= exact_below) {
      const Placement<double>& a_then = anchors->shapes[p.shape_a];
      const Placement<double> Ta_then = p.obstacle ? anchors->base * a_then : a_then;
      const Placement<double>& Tb_then = p.obstacle ? Tb : anchors->shapes[p.shape_b];
      bound = std::max(bound, anchors->lower[k] - moved(Ta_then, Ta, ga.bounding_radius) -
                                  moved(Tb_then, Tb, gb.bounding_radius));
    }
    // A lower bound of the true distance, for the next call (the capsules' by FCL may exceed theirs
    // by up to kDistanceCertificate).
    double lower = bound;
    if (bound <= exact_below && std::isfinite(exact_below) && (ga.capsule || gb.capsule)) {
      const double capsules = capsuleBound(ga, Ta, gb, Tb);
      lower = std::max(lower, capsules - kDistanceCertificate);
      bound = std::max(bound, capsules);
    }
    if (bound > exact_below) {
      data.pairs[k] = PairDistance{};
      data.pairs[k].distance = bound;
      data.pairs[k].bound_only = true;
      if (anchors) anchors->lower[k] = lower;
      continue;
    }
    data.pairs[k] = fclDistance(ga, Ta, gb, Tb);
    if (anchors) anchors->lower[k] = data.pairs[k].distance > 0 ? data.pairs[k].distance - kDistanceCertificate : kNone;
  }
  if (anchors && finite) {
    anchors->shapes = data.shape_in_base;
    anchors->base = base_pose;
  }
}

std::pair<double, int> minimumDistance(const CollisionData& data) {
  std::pair<double, int> best{std::numeric_limits<double>::infinity(), -1};
  for (size_t k = 0; k < data.pairs.size(); ++k)
    if (data.pairs[k].distance < best.first) best = {data.pairs[k].distance, static_cast<int>(k)};
  return best;
}

namespace {

// n^T J_x(p): the distance's rate along each joint for a point p (in B) fixed on body x.
Eigen::RowVectorXd pointRate(const KinematicsData& kin, int body, const Vec3<double>& p, const Vec3<double>& n_B) {
  Eigen::RowVectorXd out = Eigen::RowVectorXd::Zero(kin.axis.cols());
  for (int j = 0; j < body; ++j)
    out(j) = n_B.dot(Vec3<double>(kin.axis.col(j)).cross(p - kin.joint_origin.col(j)));
  return out;
}

}  // namespace

DistanceGradient distanceGradient(const RobotModel& model, const CollisionModel& collision, const CollisionData& data,
                                  int pair, const Placement<double>& base_pose) {
  if (pair < 0 || pair >= static_cast<int>(collision.pairs().size()) || pair >= static_cast<int>(data.pairs.size()))
    throw std::invalid_argument("distanceGradient: no pair " + std::to_string(pair));
  const CollisionPair& p = collision.pairs()[pair];
  const PairDistance& d = data.pairs[pair];
  if (d.bound_only) throw std::invalid_argument("distanceGradient: pair '" + p.name + "' was only bounded, not computed");
  DistanceGradient g;
  g.dq = Eigen::RowVectorXd::Zero(model.nq());
  if (!p.obstacle) {
    g.dq = pointRate(data.kinematics, p.body_b, d.point_b, d.normal) - pointRate(data.kinematics, p.body_a, d.point_a, d.normal);
    return g;
  }
  const Vec3<double> n_B = base_pose.R.transpose() * d.normal;
  const Vec3<double> a_B = base_pose.inverse().act(d.point_a);
  g.dq = -pointRate(data.kinematics, p.body_a, a_B, n_B);
  g.dtheta = n_B.transpose() * skew<double>(a_B);
  g.dposition = -d.normal.transpose();
  return g;
}

}  // namespace aerom
