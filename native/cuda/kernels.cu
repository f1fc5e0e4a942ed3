// Kernels for gpu_evaluation.h. The arithmetic follows the CPU code it
// stands for (flat_state.cpp's scanline raster, energy.cpp's counts,
// shape_context.cpp's cost matrix, collision.cpp's triangle tests)
// operation for operation, in the same precision and built without fused
// multiply-adds, so that the decisions (which pixel centre a polygon
// covers, whether two triangles cross) and the costs come out the same.
#include <cuda_runtime.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "kernels.h"

namespace popup::cuda {

namespace {

void check(cudaError_t status, const char* what) {
  if (status != cudaSuccess) throw std::runtime_error(std::string("CUDA ") + what + ": " + cudaGetErrorString(status));
}

// A device array that grows as batches do.
template <typename T>
struct DeviceArray {
  T* data = nullptr;
  size_t capacity = 0;
  ~DeviceArray() { cudaFree(data); }
  void reserve(size_t n) {
    if (n <= capacity) return;
    cudaFree(data);
    data = nullptr;
    capacity = 0;
    check(cudaMalloc(&data, std::max<size_t>(n, 1) * sizeof(T)), "allocation");
    capacity = n;
  }
  void upload(const std::vector<T>& host) {
    reserve(host.size());
    if (!host.empty()) check(cudaMemcpy(data, host.data(), host.size() * sizeof(T), cudaMemcpyHostToDevice), "copy to device");
  }
  void download(std::vector<T>& host, size_t n) const {
    host.resize(n);
    if (n) check(cudaMemcpy(host.data(), data, n * sizeof(T), cudaMemcpyDeviceToHost), "copy from device");
  }
};

constexpr int kThreads = 256;

// Sums over the block into one counter (kThreads threads).
__device__ void add_block_sum(unsigned long long value, unsigned long long* counter) {
  __shared__ unsigned long long warp_sums[kThreads / 32];
  for (int offset = 16; offset > 0; offset /= 2) value += __shfl_down_sync(0xffffffffu, value, offset);
  if (threadIdx.x % 32 == 0) warp_sums[threadIdx.x / 32] = value;
  __syncthreads();
  if (threadIdx.x == 0) {
    unsigned long long total = 0;
    for (int w = 0; w < kThreads / 32; ++w) total += warp_sums[w];
    if (total) atomicAdd(counter, total);
  }
  __syncthreads();
}

struct RasterArgs {
  Grid grid;
  const unsigned char* masks;  // [state][pixel]
  const int* patch_begin;
  const int* vertex_begin[2];
  const double* vertices[2];
  const double* height[2];
  const int* end_face;
  const double* end_pose;
  short* ids;                  // [individual][state][pixel]
  unsigned char* coverage;     // likewise
  unsigned long long* counts;  // [individual][kCountsPerIndividual]
};

// One pixel of one state of one individual per thread: the top patch at the
// pixel centre (even-odd by scanline crossings, as visibility() spans them),
// and the coverage counts.
__global__ void raster_kernel(RasterArgs a) {
  const int individual = blockIdx.y, state = blockIdx.z;
  const int pixels = a.grid.width * a.grid.height;
  const int pixel = blockIdx.x * blockDim.x + threadIdx.x;
  unsigned long long redundant = 0, unrepresented = 0;
  if (pixel < pixels) {
    const int row = pixel / a.grid.width, col = pixel % a.grid.width;
    const double px = a.grid.mm_per_px, ox = a.grid.origin_x, oy = a.grid.origin_y;
    const double y = oy - (row + 0.5) * px;
    const double x = ox + (col + 0.5) * px;
    double top = -1e300;
    int best = -1;
    const int first = a.patch_begin[individual], last = a.patch_begin[individual + 1];
    const int* vb = a.vertex_begin[state];
    const double* v = a.vertices[state];
    for (int p = first; p < last; ++p) {
      const int v0 = vb[p], n = vb[p + 1] - v0;
      int crossings = 0;
      for (int k = 0, j = n - 1; k < n; j = k++) {
        const double ax = v[2 * (v0 + k)], ay = v[2 * (v0 + k) + 1];
        const double bx = v[2 * (v0 + j)], by = v[2 * (v0 + j) + 1];
        if ((ay > y) != (by > y)) {
          const double c = ax + (y - ay) * (bx - ax) / (by - ay);
          // The first pixel column whose centre lies at or right of the crossing.
          if (ceil((c - ox) / px - 0.5) <= col) ++crossings;
        }
      }
      if (crossings % 2 == 0) continue;
      const double* h = a.height[state] + 3 * p;
      const double z = h[0] + h[1] * x + h[2] * y;
      if (z > top) {
        top = z;
        best = p - first;
      }
    }
    const size_t k = (static_cast<size_t>(individual) * 2 + state) * pixels + pixel;
    a.ids[k] = static_cast<short>(best);
    a.coverage[k] = best >= 0;
    const bool inside = a.masks[static_cast<size_t>(state) * pixels + pixel];
    redundant = best >= 0 && !inside;
    unrepresented = best < 0 && inside;
  }
  unsigned long long* counts = a.counts + static_cast<size_t>(individual) * kCountsPerIndividual;
  add_block_sum(redundant, counts + state);
  add_block_sum(unrepresented, counts + 2 + state);
}

// Pixels of the first state whose patch ends front up and still shows at
// the point it moved to.
__global__ void flip_kernel(RasterArgs a) {
  const int individual = blockIdx.y;
  const int pixels = a.grid.width * a.grid.height;
  const int pixel = blockIdx.x * blockDim.x + threadIdx.x;
  unsigned long long same = 0;
  if (pixel < pixels) {
    const short* first = a.ids + static_cast<size_t>(individual) * 2 * pixels;
    const short* last = first + pixels;
    const int p = first[pixel];
    const int global = a.patch_begin[individual] + p;
    if (p >= 0 && a.end_face[global] >= 0) {
      const double px = a.grid.mm_per_px, ox = a.grid.origin_x, oy = a.grid.origin_y;
      const int row = pixel / a.grid.width, col = pixel % a.grid.width;
      const double x = ox + (col + 0.5) * px, y = oy - (row + 0.5) * px;
      const double* m = a.end_pose + 12 * global;
      const double qx = m[0] * x + m[1] * y + m[2] * 0.0 + m[9];
      const double qy = m[3] * x + m[4] * y + m[5] * 0.0 + m[10];
      const int c = static_cast<int>(floor((qx - ox) / px));
      const int r = static_cast<int>(floor((oy - qy) / px));
      same = c >= 0 && c < a.grid.width && r >= 0 && r < a.grid.height && last[r * a.grid.width + c] == p;
    }
  }
  add_block_sum(same, a.counts + static_cast<size_t>(individual) * kCountsPerIndividual + 4);
}

// ---- collisions (collision.cpp) ----

struct V3 {
  double x, y, z;
};
__device__ V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
__device__ V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
__device__ V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
__device__ double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
__device__ V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
__device__ double norm(V3 a) { return sqrt(dot(a, a)); }
__device__ V3 normalized(V3 a) {
  const double n = dot(a, a);
  return n > 0 ? V3{a.x / sqrt(n), a.y / sqrt(n), a.z / sqrt(n)} : a;
}

struct Box {
  V3 lo, hi;
};
__device__ bool overlaps(const Box& a, const Box& b) {
  return a.lo.x <= b.hi.x && a.lo.y <= b.hi.y && a.lo.z <= b.hi.z && b.lo.x <= a.hi.x && b.lo.y <= a.hi.y &&
         b.lo.z <= a.hi.z;
}
__device__ void grow(Box& b, V3 p) {
  b.lo = {fmin(b.lo.x, p.x), fmin(b.lo.y, p.y), fmin(b.lo.z, p.z)};
  b.hi = {fmax(b.hi.x, p.x), fmax(b.hi.y, p.y), fmax(b.hi.z, p.z)};
}

__device__ bool erode(V3 t[3], double by) {
  const double a = norm(t[1] - t[2]), b = norm(t[2] - t[0]), c = norm(t[0] - t[1]);
  const double perimeter = a + b + c;
  const double area = 0.5 * norm(cross(t[1] - t[0], t[2] - t[0]));
  if (perimeter <= 0) return false;
  const double inradius = 2.0 * area / perimeter;
  if (inradius <= 0) return false;
  by = fmin(by, 0.5 * inradius);
  const V3 sum = (a * t[0] + b * t[1]) + c * t[2];
  const V3 incentre{sum.x / perimeter, sum.y / perimeter, sum.z / perimeter};
  const double scale = (inradius - by) / inradius;
  for (int k = 0; k < 3; ++k) t[k] = incentre + scale * (t[k] - incentre);
  return true;
}

__device__ bool segment_hits_triangle(V3 p, V3 q, const V3 t[3]) {
  const V3 dir = q - p;
  const V3 e1 = t[1] - t[0], e2 = t[2] - t[0];
  const V3 h = cross(dir, e2);
  const double det = dot(e1, h);
  const double scale = norm(e1) * norm(e2) * norm(dir);
  if (fabs(det) <= 1e-12 * scale) return false;
  const double inv = 1.0 / det;
  const V3 s = p - t[0];
  const double u = inv * dot(s, h);
  if (u <= 0.0 || u >= 1.0) return false;
  const V3 qv = cross(s, e1);
  const double v = inv * dot(dir, qv);
  if (v <= 0.0 || u + v >= 1.0) return false;
  const double along = inv * dot(e2, qv);
  return along > 0.0 && along < 1.0;
}

__device__ double component(V3 v, int i) { return i == 0 ? v.x : i == 1 ? v.y : v.z; }

__device__ bool coplanar_overlap(const V3 a[3], const V3 b[3], V3 normal) {
  const double ax = fabs(normal.x), ay = fabs(normal.y), az = fabs(normal.z);
  const int drop = (ay > ax && ay >= az) ? 1 : (az > ax && az > ay) ? 2 : 0;
  const int i = (drop + 1) % 3, j = (drop + 2) % 3;
  double ta[3][2], tb[3][2];
  for (int k = 0; k < 3; ++k) {
    ta[k][0] = component(a[k], i), ta[k][1] = component(a[k], j);
    tb[k][0] = component(b[k], i), tb[k][1] = component(b[k], j);
  }
  for (int which = 0; which < 2; ++which) {
    const double(*tri)[2] = which == 0 ? ta : tb;
    for (int k = 0; k < 3; ++k) {
      const double ex = tri[(k + 1) % 3][0] - tri[k][0], ey = tri[(k + 1) % 3][1] - tri[k][1];
      const double nx = -ey, ny = ex;
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (int m = 0; m < 3; ++m) {
        const double da = nx * ta[m][0] + ny * ta[m][1], db = nx * tb[m][0] + ny * tb[m][1];
        amin = fmin(amin, da), amax = fmax(amax, da), bmin = fmin(bmin, db), bmax = fmax(bmax, db);
      }
      if (amax <= bmin || bmax <= amin) return false;
    }
  }
  return true;
}

__device__ bool triangles_cross(V3 a[3], V3 b[3], double tolerance) {
  if (!erode(a, tolerance) || !erode(b, tolerance)) return false;
  const V3 na = normalized(cross(a[1] - a[0], a[2] - a[0]));
  const V3 nb = normalized(cross(b[1] - b[0], b[2] - b[0]));
  if (norm(cross(na, nb)) < 1e-9 && fabs(dot(na, b[0] - a[0])) < tolerance) return coplanar_overlap(a, b, na);
  for (int k = 0; k < 3; ++k) {
    if (segment_hits_triangle(a[k], a[(k + 1) % 3], b)) return true;
    if (segment_hits_triangle(b[k], b[(k + 1) % 3], a)) return true;
  }
  return false;
}

struct CollisionArgs {
  const int* block_individual;  // per block
  const int* sample_begin;
  const int* body_count;
  const long long* pose_begin;
  const double* poses;
  const int* patch_begin;
  const int* patch_body;
  const int* vertex_begin;
  const double* vertices;
  const int* triangle_begin;
  const int* triangles;
  const int* task_begin;
  const unsigned* tasks;
  double tolerance;
  bool ground;
  int* hits;
};

// One sample of one individual per block: the posed vertices and boxes in
// shared memory, then the triangle pairs of the patch pairs that may not
// touch, culled by boxes as find_collisions culls them.
__global__ void collision_kernel(CollisionArgs a) {
  extern __shared__ double shared[];
  const int individual = a.block_individual[blockIdx.x];
  volatile int* hit = a.hits + individual;
  if (*hit) return;
  const int sample = blockIdx.x - a.sample_begin[individual];
  const int bodies = a.body_count[individual];
  const int first_patch = a.patch_begin[individual], patches = a.patch_begin[individual + 1] - first_patch;
  const int first_vertex = a.vertex_begin[first_patch];
  const int vertices = a.vertex_begin[first_patch + patches] - first_vertex;
  const int first_triangle = a.triangle_begin[individual];
  const int triangles = a.triangle_begin[individual + 1] - first_triangle;
  V3* world = reinterpret_cast<V3*>(shared);
  Box* patch_box = reinterpret_cast<Box*>(world + vertices);
  Box* triangle_box = patch_box + patches;
  const double* poses = a.poses + 12 * (a.pose_begin[individual] + static_cast<long long>(sample) * bodies);

  for (int p = threadIdx.x; p < patches; p += blockDim.x) {
    const double* m = poses + 12 * a.patch_body[first_patch + p];
    const int v0 = a.vertex_begin[first_patch + p] - first_vertex;
    const int v1 = a.vertex_begin[first_patch + p + 1] - first_vertex;
    Box box{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
    for (int v = v0; v < v1; ++v) {
      const double x = a.vertices[2 * (first_vertex + v)], y = a.vertices[2 * (first_vertex + v) + 1];
      const V3 q{m[0] * x + m[1] * y + m[2] * 0.0 + m[9], m[3] * x + m[4] * y + m[5] * 0.0 + m[10],
                 m[6] * x + m[7] * y + m[8] * 0.0 + m[11]};
      world[v] = q;
      grow(box, q);
    }
    patch_box[p] = box;
    if (a.ground && a.patch_body[first_patch + p] != 0 && box.lo.z < -a.tolerance) *hit = 1;
  }
  __syncthreads();
  const int* tri = a.triangles + 4 * first_triangle;
  for (int t = threadIdx.x; t < triangles; t += blockDim.x) {
    Box box{world[tri[4 * t]], world[tri[4 * t]]};
    grow(box, world[tri[4 * t + 1]]);
    grow(box, world[tri[4 * t + 2]]);
    triangle_box[t] = box;
  }
  __syncthreads();
  const int task0 = a.task_begin[individual], task1 = a.task_begin[individual + 1];
  for (int k = task0 + threadIdx.x; k < task1; k += blockDim.x) {
    if ((k - task0) % 1024 == 0 && *hit) return;
    const unsigned task = a.tasks[k];
    const int ta = static_cast<int>(task >> 16), tb = static_cast<int>(task & 0xffffu);
    const int pb = tri[4 * tb + 3];
    if (!overlaps(patch_box[tri[4 * ta + 3]], patch_box[pb])) continue;
    if (!overlaps(triangle_box[ta], patch_box[pb])) continue;
    if (!overlaps(triangle_box[ta], triangle_box[tb])) continue;
    V3 x[3] = {world[tri[4 * ta]], world[tri[4 * ta + 1]], world[tri[4 * ta + 2]]};
    V3 y[3] = {world[tri[4 * tb]], world[tri[4 * tb + 1]], world[tri[4 * tb + 2]]};
    if (triangles_cross(x, y, a.tolerance)) *hit = 1;
  }
}

// ---- shape context (shape_context.cpp) ----

struct ShapeArgs {
  int n, bins;
  const int* state;
  const int* nonzero_begin;
  const int* nonzero_offset;
  const int* nonzero_bins;
  const float* nonzero_values;
  const float* pattern_histograms;  // [state][n x bins]
  const float* pattern_sums;        // [state][n]
  float* cost;                      // [outline][n x n]
  double* total;
};

// The chi-squared cost matrix, one outline per block, in the order of the
// CPU's sums.
__global__ void shape_cost_kernel(ShapeArgs a) {
  const int o = blockIdx.x, n = a.n;
  const float* g_columns = a.pattern_histograms + static_cast<size_t>(a.state[o]) * n * a.bins;
  const float* g_sums = a.pattern_sums + static_cast<size_t>(a.state[o]) * n;
  const int* begin = a.nonzero_begin + static_cast<size_t>(o) * (n + 1);
  const int* bins = a.nonzero_bins + a.nonzero_offset[o];
  const float* values = a.nonzero_values + a.nonzero_offset[o];
  float* cost = a.cost + static_cast<size_t>(o) * n * n;
  for (int k = threadIdx.x; k < n * n; k += blockDim.x) {
    const int i = k / n, j = k % n;
    float chi = 0.0f, visited = 0.0f;
    for (int z = begin[i]; z < begin[i + 1]; ++z) {
      const size_t bin = static_cast<size_t>(bins[z]);
      const float g = g_columns[bin * n + j], h = values[z];
      chi += (g - h) * (g - h) / (g + h);
      visited += g;
    }
    cost[k] = fmaxf(0.0f, 0.5f * (chi + (g_sums[j] - visited)));
  }
}

// The optimal assignment on the cost matrix, one warp per outline: the
// Hungarian method with potentials (rows added one by one, each by a
// shortest augmenting path), its scans over the columns spread over the
// lanes. The CPU uses Jonker-Volgenant, another exact method: both reach
// the optimum, so the totals agree unless two assignments tie to rounding.
__global__ void assignment_kernel(ShapeArgs a) {
  extern __shared__ double lap[];
  const int o = blockIdx.x, n = a.n, lane = threadIdx.x;
  const float* c = a.cost + static_cast<size_t>(o) * n * n;
  // Index 0 is the dummy row and column of the method; rows and columns 1..n.
  double* u = lap;
  double* v = u + n + 1;
  double* minv = v + n + 1;
  int* row_of = reinterpret_cast<int*>(minv + n + 1);  // p: the row in each column
  int* way = row_of + n + 1;
  int* used = way + n + 1;
  const double infinity = 1e300;
  for (int j = lane; j <= n; j += 32) u[j] = v[j] = 0.0, row_of[j] = 0;
  __syncwarp();
  for (int i = 1; i <= n; ++i) {
    for (int j = lane; j <= n; j += 32) minv[j] = infinity, used[j] = 0;
    if (lane == 0) row_of[0] = i;
    __syncwarp();
    int j0 = 0;
    do {
      if (lane == 0) used[j0] = 1;
      __syncwarp();
      const int i0 = row_of[j0];
      double delta = infinity;
      int j1 = n + 1;
      for (int j = 1 + lane; j <= n; j += 32) {
        if (used[j]) continue;
        const double current = static_cast<double>(c[(i0 - 1) * n + (j - 1)]) - u[i0] - v[j];
        if (current < minv[j]) minv[j] = current, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;
      }
      for (int offset = 16; offset > 0; offset /= 2) {
        const double other_delta = __shfl_down_sync(0xffffffffu, delta, offset);
        const int other_j = __shfl_down_sync(0xffffffffu, j1, offset);
        if (other_delta < delta || (other_delta == delta && other_j < j1)) delta = other_delta, j1 = other_j;
      }
      delta = __shfl_sync(0xffffffffu, delta, 0);
      j1 = __shfl_sync(0xffffffffu, j1, 0);
      __syncwarp();
      for (int j = lane; j <= n; j += 32) {
        if (used[j]) {
          u[row_of[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      __syncwarp();
      j0 = j1;
    } while (row_of[j0] != 0);
    if (lane == 0) {
      do {
        const int j1 = way[j0];
        row_of[j0] = row_of[j1];
        j0 = j1;
      } while (j0 != 0);
    }
    __syncwarp();
  }
  if (lane == 0) {
    // Summed by row, as the CPU sums.
    int* column_of = used;
    for (int j = 1; j <= n; ++j) column_of[row_of[j] - 1] = j - 1;
    double total = 0.0;
    for (int i = 0; i < n; ++i) total += c[i * n + column_of[i]];
    a.total[o] = total / n;
  }
}

}  // namespace

struct Kernels::State {
  Grid grid;
  std::string name;
  DeviceArray<unsigned char> masks;
  // Rasters.
  DeviceArray<int> patch_begin, vertex_begin[2], end_face;
  DeviceArray<double> vertices[2], height[2], end_pose;
  DeviceArray<short> ids;
  DeviceArray<unsigned char> coverage;
  DeviceArray<unsigned long long> counts;
  // Collisions.
  DeviceArray<int> block_individual, sample_begin, body_count, c_patch_begin, patch_body, c_vertex_begin,
      triangle_begin, triangles, task_begin, hits;
  DeviceArray<long long> pose_begin;
  DeviceArray<double> poses, c_vertices;
  DeviceArray<unsigned> tasks;
  // Shape context.
  int samples = 0, bins = 0;
  DeviceArray<float> pattern_histograms, pattern_sums, nonzero_values, cost;
  DeviceArray<int> shape_state, nonzero_begin, nonzero_offset, nonzero_bins;
  DeviceArray<double> total;
  int shared_limit = 48 * 1024;
};

std::string Kernels::unavailable_reason() {
  int count = 0;
  const cudaError_t status = cudaGetDeviceCount(&count);
  if (status != cudaSuccess) return std::string("no usable CUDA device (") + cudaGetErrorString(status) + ")";
  if (count == 0) return "no CUDA device on this machine";
  return {};
}

Kernels::Kernels(const Grid& grid, const std::vector<unsigned char>& mask0, const std::vector<unsigned char>& mask1)
    : state_(std::make_unique<State>()) {
  const std::string why = unavailable_reason();
  if (!why.empty()) throw std::runtime_error(why);
  state_->grid = grid;
  cudaDeviceProp properties{};
  check(cudaGetDeviceProperties(&properties, 0), "device properties");
  state_->name = properties.name;
  state_->shared_limit = static_cast<int>(properties.sharedMemPerBlockOptin);
  check(cudaFuncSetAttribute(collision_kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, state_->shared_limit),
        "shared memory limit");
  std::vector<unsigned char> masks(mask0);
  masks.insert(masks.end(), mask1.begin(), mask1.end());
  state_->masks.upload(masks);
}

Kernels::~Kernels() = default;

std::string Kernels::device_name() const { return state_->name; }

void Kernels::rasters(const RasterBatch& batch, std::vector<long long>& counts, std::vector<unsigned char>& coverage) {
  State& s = *state_;
  const int n = batch.individuals();
  const size_t pixels = static_cast<size_t>(s.grid.width) * s.grid.height;
  counts.assign(static_cast<size_t>(n) * kCountsPerIndividual, 0);
  coverage.clear();
  if (n == 0) return;
  s.patch_begin.upload(batch.patch_begin);
  for (int st = 0; st < 2; ++st) {
    s.vertex_begin[st].upload(batch.vertex_begin[st]);
    s.vertices[st].upload(batch.vertices[st]);
    s.height[st].upload(batch.height[st]);
  }
  s.end_face.upload(batch.end_face);
  s.end_pose.upload(batch.end_pose);
  s.ids.reserve(2 * pixels * n);
  s.coverage.reserve(2 * pixels * n);
  s.counts.reserve(static_cast<size_t>(n) * kCountsPerIndividual);
  check(cudaMemset(s.counts.data, 0, static_cast<size_t>(n) * kCountsPerIndividual * sizeof(unsigned long long)),
        "clearing counts");
  RasterArgs args{s.grid,
                  s.masks.data,
                  s.patch_begin.data,
                  {s.vertex_begin[0].data, s.vertex_begin[1].data},
                  {s.vertices[0].data, s.vertices[1].data},
                  {s.height[0].data, s.height[1].data},
                  s.end_face.data,
                  s.end_pose.data,
                  s.ids.data,
                  s.coverage.data,
                  s.counts.data};
  const unsigned tiles = static_cast<unsigned>((pixels + kThreads - 1) / kThreads);
  raster_kernel<<<dim3(tiles, n, 2), kThreads>>>(args);
  check(cudaGetLastError(), "raster kernel launch");
  flip_kernel<<<dim3(tiles, n, 1), kThreads>>>(args);
  check(cudaGetLastError(), "flip kernel launch");
  std::vector<unsigned long long> raw;
  s.counts.download(raw, static_cast<size_t>(n) * kCountsPerIndividual);
  for (size_t i = 0; i < raw.size(); ++i) counts[i] = static_cast<long long>(raw[i]);
  s.coverage.download(coverage, 2 * pixels * n);
}

void Kernels::collisions(const CollisionBatch& batch, std::vector<int>& hits) {
  State& s = *state_;
  const int n = batch.individuals();
  hits.assign(static_cast<size_t>(n), 0);
  if (n == 0) return;
  std::vector<int> block_individual;
  size_t shared_needed = 0;
  for (int i = 0; i < n; ++i) {
    for (int k = batch.sample_begin[i]; k < batch.sample_begin[i + 1]; ++k) block_individual.push_back(i);
    const int p0 = batch.patch_begin[i], p1 = batch.patch_begin[i + 1];
    const size_t vertices = static_cast<size_t>(batch.vertex_begin[p1] - batch.vertex_begin[p0]);
    const size_t triangles = static_cast<size_t>(batch.triangle_begin[i + 1] - batch.triangle_begin[i]);
    shared_needed = std::max(shared_needed, vertices * 3 * sizeof(double) + (p1 - p0 + triangles) * sizeof(double) * 6);
  }
  if (block_individual.empty()) return;
  if (shared_needed > static_cast<size_t>(s.shared_limit))
    throw std::runtime_error("a design has too many patch vertices for the GPU collision test (" +
                             std::to_string(shared_needed) + " bytes of shared memory needed)");
  s.block_individual.upload(block_individual);
  s.sample_begin.upload(batch.sample_begin);
  s.body_count.upload(batch.body_count);
  s.pose_begin.upload(batch.pose_begin);
  s.poses.upload(batch.poses);
  s.c_patch_begin.upload(batch.patch_begin);
  s.patch_body.upload(batch.patch_body);
  s.c_vertex_begin.upload(batch.vertex_begin);
  s.c_vertices.upload(batch.vertices);
  s.triangle_begin.upload(batch.triangle_begin);
  s.triangles.upload(batch.triangles);
  s.task_begin.upload(batch.task_begin);
  s.tasks.upload(batch.tasks);
  s.hits.reserve(static_cast<size_t>(n));
  check(cudaMemset(s.hits.data, 0, static_cast<size_t>(n) * sizeof(int)), "clearing flags");
  CollisionArgs args{s.block_individual.data, s.sample_begin.data, s.body_count.data, s.pose_begin.data,
                     s.poses.data, s.c_patch_begin.data, s.patch_body.data, s.c_vertex_begin.data,
                     s.c_vertices.data, s.triangle_begin.data, s.triangles.data, s.task_begin.data,
                     s.tasks.data, batch.tolerance_mm, batch.ground_collision, s.hits.data};
  collision_kernel<<<static_cast<unsigned>(block_individual.size()), 128, shared_needed>>>(args);
  check(cudaGetLastError(), "collision kernel launch");
  s.hits.download(hits, static_cast<size_t>(n));
}

void Kernels::set_patterns(int samples, int bins, const std::vector<float> histograms[2],
                           const std::vector<float> row_sums[2]) {
  State& s = *state_;
  s.samples = samples;
  s.bins = bins;
  std::vector<float> h(histograms[0]), r(row_sums[0]);
  h.insert(h.end(), histograms[1].begin(), histograms[1].end());
  r.insert(r.end(), row_sums[1].begin(), row_sums[1].end());
  s.pattern_histograms.upload(h);
  s.pattern_sums.upload(r);
}

void Kernels::shape_costs(const ShapeBatch& batch, std::vector<double>& costs) {
  State& s = *state_;
  const int m = batch.outlines();
  costs.clear();
  if (m == 0) return;
  const size_t n = static_cast<size_t>(s.samples);
  s.shape_state.upload(batch.state);
  s.nonzero_values.upload(batch.nonzero_values);
  s.nonzero_begin.upload(batch.nonzero_begin);
  s.nonzero_offset.upload(batch.nonzero_offset);
  s.nonzero_bins.upload(batch.nonzero_bins);
  s.cost.reserve(n * n * m);
  s.total.reserve(static_cast<size_t>(m));
  ShapeArgs args{s.samples, s.bins, s.shape_state.data, s.nonzero_begin.data, s.nonzero_offset.data,
                 s.nonzero_bins.data, s.nonzero_values.data, s.pattern_histograms.data, s.pattern_sums.data,
                 s.cost.data, s.total.data};
  shape_cost_kernel<<<static_cast<unsigned>(m), kThreads>>>(args);
  check(cudaGetLastError(), "shape cost kernel launch");
  const size_t lap_bytes = (n + 1) * (3 * sizeof(double) + 3 * sizeof(int));
  assignment_kernel<<<static_cast<unsigned>(m), 32, lap_bytes>>>(args);
  check(cudaGetLastError(), "assignment kernel launch");
  s.total.download(costs, static_cast<size_t>(m));
}

}  // namespace popup::cuda
