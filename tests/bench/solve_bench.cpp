// rayfold-bench-solve: the texture solver's figures (docs/design.md, "Figures"). On a synthetic
// floor-like view it measures the achieved bandwidth of the A·x and Aᵀ·r kernels as a fraction
// of the device's buffer-copy bandwidth, measured in the same run, the same for the host
// solver's products against a host memcpy, and CG iterations to tolerance.
//
// Bytes a product y = M·x moves (sliced ELL, vec4 vectors):
//   8·slices (offset, width) + 8·stored entries (column, weight; padding included)
//   + 16·nonzeros (one x gather each) + 16·rows (y written).
// The copy moves 2·size (read and write). "compulsory" counts x once (16·columns) instead of
// per gather: the traffic a perfect cache would leave. "stream" is the solver's unit-stride
// vector update, the ceiling of a compute shader that gathers nothing.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/core/command_line.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/program.h"
#include "engine/core/thread_pool.h"
#include "engine/gpu/buffer.h"
#include "engine/infer/device_sparse_matrix.h"
#include "engine/infer/host_cgls_solver.h"
#include "engine/infer/least_squares.h"
#include "engine/infer/solve_kernels.h"
#include "tests/support/synthetic_matrix.h"

namespace rayfold {
namespace {

struct BenchOptions {
  uint32_t rows = 300000;
  uint32_t texels = 512 * 512;  // level 0; the full chain is added
  int repeats = 20;
  std::filesystem::path out = "bench-results/solve.json";
};

// Best wall-clock seconds per repetition over three submissions of `repeats` repetitions each.
double seconds_per_repeat(gpu::Context& context, int repeats,
                          const std::function<void(const vk::raii::CommandBuffer&)>& once) {
  double best = INFINITY;
  for (int trial = 0; trial < 3; ++trial) {
    const auto start = std::chrono::steady_clock::now();
    context.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
      for (int i = 0; i < repeats; ++i) {
        once(cmd);
        barrier_between_passes(cmd);
      }
    });
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / repeats);
  }
  return best;
}

// A product's time and traffic as rates and as fractions of the copy's rate.
nlohmann::json traffic_figures(double seconds, double bytes, double compulsory, double copy_bytes_per_second) {
  return {{"seconds", seconds},
          {"bytes", bytes},
          {"bytes_per_second", bytes / seconds},
          {"fraction_of_copy", bytes / seconds / copy_bytes_per_second},
          {"compulsory_bytes", compulsory},
          {"compulsory_fraction_of_copy", compulsory / seconds / copy_bytes_per_second}};
}

nlohmann::json product_figures(gpu::Context& context, const SolveKernels& kernels, const DeviceSparseMatrix& m,
                               int repeats, double copy_bytes_per_second) {
  gpu::Buffer x = make_device_vector(context, m.columns()), y = make_device_vector(context, m.rows());
  std::vector<glm::vec4> values(m.columns());
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  for (glm::vec4& v : values) v = glm::vec4(uniform(rng), uniform(rng), uniform(rng), 0.0f);
  x.upload(context, std::span<const glm::vec4>(values));
  const double seconds =
      seconds_per_repeat(context, repeats, [&](const vk::raii::CommandBuffer& cmd) { kernels.multiply(cmd, m, x, y); });
  const double matrix_bytes = 8.0 * m.slice_count() + 8.0 * m.stored_entries();
  const double bytes = matrix_bytes + 16.0 * m.nonzeros() + 16.0 * m.rows();
  const double compulsory = matrix_bytes + 16.0 * m.columns() + 16.0 * m.rows();
  nlohmann::json figures = {{"rows", m.rows()},
                            {"columns", m.columns()},
                            {"nonzeros", m.nonzeros()},
                            {"stored_entries", m.stored_entries()},
                            {"chunks", m.chunks().size()}};
  figures.update(traffic_figures(seconds, bytes, compulsory, copy_bytes_per_second));
  return figures;
}

// The same on the host: best wall-clock seconds per call of once(i) over three runs of `repeats`.
double host_seconds_per_repeat(int repeats, const std::function<void(int)>& once) {
  double best = INFINITY;
  for (int trial = 0; trial < 3; ++trial) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < repeats; ++i) once(i);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / repeats);
  }
  return best;
}

// The same product as the host solver runs it (HostCglsSolver, the path on a CPU device), against
// a host memcpy of 2 × 64 MiB in the same run. Compressed rows move 4·(rows + 1) row starts,
// 8·nonzeros (column, weight), 16·nonzeros gathers and 16·rows writes; the cores' caches serve
// most gathers (x of a 512² chain is 5.6 MiB), so that count can pass the copy's rate, and the
// compulsory count reads x once (16·columns).
nlohmann::json host_product_figures(const HostCglsSolver& solver, const SparseMatrix& m, int repeats,
                                    double copy_bytes_per_second) {
  HostCglsSolver::Vector x(m.columns), y(m.rows);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  for (auto& v : x) v = HostCglsSolver::Rgb4{uniform(rng), uniform(rng), uniform(rng), 0.0f};
  const double best = host_seconds_per_repeat(repeats, [&](int) { solver.multiply(m, x, y); });
  const double bytes = 4.0 * (m.rows + 1) + 24.0 * m.nonzeros() + 16.0 * m.rows;
  const double compulsory = 4.0 * (m.rows + 1) + 8.0 * m.nonzeros() + 16.0 * m.columns + 16.0 * m.rows;
  nlohmann::json figures = {{"rows", m.rows}, {"columns", m.columns}, {"nonzeros", m.nonzeros()}};
  figures.update(traffic_figures(best, bytes, compulsory, copy_bytes_per_second));
  return figures;
}

nlohmann::json host_copy_figures(int repeats) {
  const size_t size = size_t{64} << 20;
  std::vector<char> source(size, 1), destination(size, 0);
  const double best = host_seconds_per_repeat(repeats, [&](int i) {
    source[size_t(i) % size] = char(i);  // a new source each time, so no copy is elided
    std::memcpy(destination.data(), source.data(), size);
  });
  return {{"buffer_bytes", size}, {"seconds", best}, {"bytes", 2.0 * size}, {"bytes_per_second", 2.0 * size / best}};
}

// y = a·x + b·y over n vec4 elements moves 48·n bytes with unit-stride access only: what a
// compute shader reaches on this device when it gathers nothing.
nlohmann::json stream_figures(gpu::Context& context, const SolveKernels& kernels, uint32_t n, int repeats,
                              double copy_bytes_per_second) {
  gpu::Buffer x = make_device_vector(context, n), y = make_device_vector(context, n);
  const double seconds = seconds_per_repeat(context, repeats, [&](const vk::raii::CommandBuffer& cmd) {
    kernels.combine(cmd, glm::vec4(0.5f), x, glm::vec4(0.5f), y, n);
  });
  const double bytes = 48.0 * n;
  return {{"elements", n},
          {"seconds", seconds},
          {"bytes", bytes},
          {"bytes_per_second", bytes / seconds},
          {"fraction_of_copy", bytes / seconds / copy_bytes_per_second}};
}

nlohmann::json copy_figures(gpu::Context& context, int repeats) {
  const vk::DeviceSize size = 64ull << 20;
  const gpu::Buffer source(context, size, vk::BufferUsageFlagBits::eTransferSrc, gpu::MemoryUse::DeviceLocal);
  const gpu::Buffer destination(context, size, vk::BufferUsageFlagBits::eTransferDst, gpu::MemoryUse::DeviceLocal);
  context.submit_and_wait(
      [&](const vk::raii::CommandBuffer& cmd) { cmd.fillBuffer(source.handle(), 0, VK_WHOLE_SIZE, 0x3f800000u); });
  const double seconds = seconds_per_repeat(context, repeats, [&](const vk::raii::CommandBuffer& cmd) {
    cmd.copyBuffer(source.handle(), destination.handle(), vk::BufferCopy{.size = size});
  });
  return {{"buffer_bytes", size},
          {"seconds", seconds},
          {"bytes", 2.0 * size},
          {"bytes_per_second", 2.0 * size / seconds}};
}

int run(gpu::Context& context, const BenchOptions& options) {
  const auto size = static_cast<uint32_t>(std::max(1.0, std::round(std::sqrt(static_cast<double>(options.texels)))));
  const auto width = static_cast<uint32_t>(std::max(1.0, std::round(std::sqrt(options.rows * 4.0 / 3.0))));
  const uint32_t height = std::max(1u, options.rows / width);
  // Trilinear everywhere: the level of detail runs from ¼ at the bottom to 1¾ at the top.
  const RenderingMatrix a = test::floor_view(size, width, height, 0.25f, 1.75f);
  const uint32_t texels = a.texels.texel_count();
  std::vector<glm::vec3> b = test::render(a, test::random_texture(texels, 0.0f, 1.0f, 1));
  const SolveSettings settings;
  const Observation view{&a, b};
  const RegularizedSystem system = build_regularized_system(std::span(&view, 1), settings.pyramid_weight);

  const SolveKernels kernels(context);
  const nlohmann::json copy = copy_figures(context, options.repeats);
  const double copy_rate = copy["bytes_per_second"];
  const nlohmann::json stream = stream_figures(context, kernels, 1u << 20, options.repeats, copy_rate);
  const DeviceSparseMatrix forward(context, system.matrix, context.info().max_storage_range);
  const nlohmann::json multiply = product_figures(context, kernels, forward, options.repeats, copy_rate);
  ThreadPool pool;
  const SparseMatrix transposed = transpose(system.matrix, pool);
  const DeviceSparseMatrix adjoint(context, transposed, context.info().max_storage_range);
  const nlohmann::json multiply_transpose = product_figures(context, kernels, adjoint, options.repeats, copy_rate);

  // The host path runs the same system's products on this machine's cores.
  const HostCglsSolver host(system.matrix, system.rhs, CgForm::LeastSquares, pool);
  const nlohmann::json host_copy = host_copy_figures(options.repeats);
  const double host_copy_rate = host_copy["bytes_per_second"];
  const nlohmann::json host_multiply = host_product_figures(host, system.matrix, options.repeats, host_copy_rate);
  const nlohmann::json host_multiply_transpose =
      host_product_figures(host, transposed, options.repeats, host_copy_rate);

  const auto start = std::chrono::steady_clock::now();
  const SolveResult solve = solve_system(context, system, settings);
  const double solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const nlohmann::json report = {
      {"benchmark", "solve"},
      {"device", context.info().name},
      {"image", {width, height}},
      {"texture", size},
      {"data_rows", a.rows()},
      {"texels", texels},
      {"copy", copy},
      {"stream", stream},
      {"multiply", multiply},
      {"multiply_transpose", multiply_transpose},
      {"host",
       {{"threads", pool.size()},
        {"copy", host_copy},
        {"multiply", host_multiply},
        {"multiply_transpose", host_multiply_transpose}}},
      {"cg",
       {{"iterations", solve.iterations},
        {"range_passes", solve.range_passes},
        {"relative_residual", solve.relative_residual},
        {"tolerance", settings.tolerance},
        {"used_normal_matrix", solve.used_normal_matrix},
        {"seconds", solve_seconds}}},
      {"goal_fraction_of_copy", 0.5},
      {"bytes_formula",
       "8·slices + 8·stored_entries + 16·nonzeros (x gathers) + 16·rows (y writes); copy: 2·buffer_bytes"}};

  const std::string line = fmt::format(
      "| {} | {}×{} rows, {} texels | A·x {:.2f} GB/s ({:.0f}% of copy, goal 50%) | Aᵀ·r {:.2f} GB/s ({:.0f}%) | copy "
      "{:.2f} GB/s | "
      "streaming y = a·x + b·y {:.0f}% | host ({} threads): A·x {:.2f} GB/s ({:.0f}% of memcpy, {:.0f}% compulsory), "
      "Aᵀ·r {:.2f} GB/s ({:.0f}%, {:.0f}%), memcpy {:.2f} GB/s | {} CG iterations to {:.0e} ({}) |",
      context.info().name, width, height, texels, multiply["bytes_per_second"].get<double>() / 1e9,
      100.0 * multiply["fraction_of_copy"].get<double>(), multiply_transpose["bytes_per_second"].get<double>() / 1e9,
      100.0 * multiply_transpose["fraction_of_copy"].get<double>(), copy_rate / 1e9,
      100.0 * stream["fraction_of_copy"].get<double>(), pool.size(),
      host_multiply["bytes_per_second"].get<double>() / 1e9, 100.0 * host_multiply["fraction_of_copy"].get<double>(),
      100.0 * host_multiply["compulsory_fraction_of_copy"].get<double>(),
      host_multiply_transpose["bytes_per_second"].get<double>() / 1e9,
      100.0 * host_multiply_transpose["fraction_of_copy"].get<double>(),
      100.0 * host_multiply_transpose["compulsory_fraction_of_copy"].get<double>(), host_copy_rate / 1e9,
      solve.iterations, settings.tolerance, solve.used_normal_matrix ? "AᵀA" : "CGLS");
  if (options.out.has_parent_path()) std::filesystem::create_directories(options.out.parent_path());
  write_text_file_atomic(options.out, report.dump(2) + "\n");
  std::filesystem::path markdown = options.out;
  write_text_file_atomic(markdown.replace_extension(".md"), line + "\n");
  fmt::print("{}\n", line);
  return 0;
}

}  // namespace
}  // namespace rayfold

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-bench-solve", [&] {
    CLI::App app{"Bandwidth of the texture solver's sparse products and CG iterations to tolerance.",
                 "rayfold-bench-solve"};
    cli::CommonOptions common;
    common.device = "cpu";
    cli::add_common_options(app, common);
    BenchOptions options;
    app.add_option("--rows", options.rows, "Pixels (rows) of the synthetic view")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option("--texels", options.texels, "Texels of the finest level (a square texture)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option("--repeats", options.repeats, "Kernel repetitions per timed submission")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option("--out", options.out, "JSON output; a .md line goes beside it")->capture_default_str();
    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    gpu::ContextOptions device_options;
    device_options.device = gpu::parse_device_preference(common.device);
    device_options.validation = common.validation;
    gpu::Context context(device_options);
    const int code = run(context, options);
    if (context.validation_log()) context.validation_log()->require_empty();
    return code;
  });
}
