#include "cooker/shell_inside.hpp"

#include "cooker/random.hpp"
#include "shared/util/error.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace fdem::cooker {

struct ShellQuery::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  Vec3 origin = Vec3::Zero();
  // float rounding of the BVH is far below this; it pads every query radius.
  double pad = 0.0;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

void embree_error(void*, RTCError code, const char* message) {
  // Errors surface through rtcGetDeviceError below; nothing to do here but keep
  // Embree from printing to stderr.
  (void)code;
  (void)message;
}

void check(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) throw_runtime("Embree failed in ", what, " (error code ", int(e), ")");
}

struct NearArgs {
  const ShellGeometry* geometry;
  Vec3 p;
  double radius2;
  std::vector<Index>* out;
};

bool collect_near(RTCPointQueryFunctionArguments* args) {
  auto* a = static_cast<NearArgs*>(args->userPtr);
  const Index t = args->primID;
  if (a->geometry->closest_on_triangle(t, a->p).distance2 <= a->radius2) a->out->push_back(t);
  return false;
}

struct ClosestArgs {
  const ShellGeometry* geometry;
  Vec3 p;
  double best2;
  TrianglePoint best;
  Index triangle = -1;
  double pad;
};

bool shrink_to_closest(RTCPointQueryFunctionArguments* args) {
  auto* a = static_cast<ClosestArgs*>(args->userPtr);
  const Index t = args->primID;
  const TrianglePoint tp = a->geometry->closest_on_triangle(t, a->p);
  // Equal distances (a shared edge or vertex): the lower id wins, so the
  // answer never depends on the BVH's visiting order.
  if (tp.distance2 < a->best2 || (tp.distance2 == a->best2 && t < a->triangle)) {
    a->best2 = tp.distance2;
    a->best = tp;
    a->triangle = t;
    args->query->radius = static_cast<float>(std::sqrt(tp.distance2) + a->pad);
    return true;
  }
  return false;
}

} // namespace

ShellQuery::ShellQuery(const ShellGeometry& geometry)
    : geometry_(geometry), impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const Box3 box = geometry.bbox();
  m.origin = 0.5 * (box.lo + box.hi);
  m.pad = 1e-5 * box.size().norm();

  m.device = rtcNewDevice("verbose=0");
  if (!m.device) throw_runtime("Embree: cannot create a device");
  rtcSetDeviceErrorFunction(m.device, embree_error, nullptr);
  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_HIGH);

  RTCGeometry g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  const Index nv = geometry.vertices().rows(), nt = geometry.num_triangles();
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0,
                                                         RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
  check(m.device, "allocating the shell buffers");
  for (Index v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k)
      vb[3 * v + k] = static_cast<float>(geometry.vertices()(v, k) - m.origin[k]);
  for (Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) ib[3 * t + k] = static_cast<unsigned>(geometry.triangles()(t, k));
  rtcCommitGeometry(g);
  rtcAttachGeometry(m.scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(m.scene);
  check(m.device, "building the shell's BVH");
}

ShellQuery::~ShellQuery() = default;

bool ShellQuery::inside(const Vec3& p) const {
  const Impl& m = *impl_;
  // Directions from the point's bits: deterministic, uncorrelated between points.
  std::uint64_t h = 0;
  for (int k = 0; k < 3; ++k) h = h * 0x100000001b3ULL ^ std::bit_cast<std::uint64_t>(p[k]);
  Rng rng(h, stream(Stream::inside_rays, 0));
  int votes_inside = 0;
  for (int ray = 0; ray < 3; ++ray) {
    Vec3 d;
    do {
      d = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    } while (d.squaredNorm() > 1.0 || d.squaredNorm() < 1e-4);
    d.normalize();
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh{};
    const Vec3 o = p - m.origin;
    rh.ray.org_x = static_cast<float>(o.x());
    rh.ray.org_y = static_cast<float>(o.y());
    rh.ray.org_z = static_cast<float>(o.z());
    rh.ray.dir_x = static_cast<float>(d.x());
    rh.ray.dir_y = static_cast<float>(d.y());
    rh.ray.dir_z = static_cast<float>(d.z());
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(m.scene, &context, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID &&
        geometry_.pseudonormal(rh.hit.primID, Feature::face).dot(d) > 0.0)
      ++votes_inside;
    if (votes_inside == 2 || votes_inside + (2 - ray) < 2) break; // decided
  }
  return votes_inside >= 2;
}

void ShellQuery::triangles_within(const Vec3& p, double radius, std::vector<Index>& out) const {
  const Impl& m = *impl_;
  out.clear();
  NearArgs args{&geometry_, p, radius * radius, &out};
  RTCPointQuery q;
  const Vec3 o = p - m.origin;
  q.x = static_cast<float>(o.x());
  q.y = static_cast<float>(o.y());
  q.z = static_cast<float>(o.z());
  q.time = 0.0f;
  q.radius = static_cast<float>(radius + m.pad);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(m.scene, &q, &context, collect_near, &args);
  std::sort(out.begin(), out.end());
}

ShellQuery::Closest ShellQuery::closest(const Vec3& p, double max_distance) const {
  const Impl& m = *impl_;
  ClosestArgs args{&geometry_, p, max_distance * max_distance, {}, -1, m.pad};
  RTCPointQuery q;
  const Vec3 o = p - m.origin;
  q.x = static_cast<float>(o.x());
  q.y = static_cast<float>(o.y());
  q.z = static_cast<float>(o.z());
  q.time = 0.0f;
  q.radius = static_cast<float>(max_distance + m.pad);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(m.scene, &q, &context, shrink_to_closest, &args);
  Closest c;
  if (args.triangle < 0) return c;
  c.found = true;
  c.distance = std::sqrt(args.best2);
  c.point = args.best.point;
  c.triangle = args.triangle;
  c.inside = (p - c.point).dot(geometry_.pseudonormal(args.triangle, args.best.feature)) < 0.0;
  return c;
}

} // namespace fdem::cooker
