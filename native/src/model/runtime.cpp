#include "flowmotion/model/runtime.hpp"

#include <link.h>
#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <thread>

namespace flowmotion {
namespace {

std::string classify_blas(const std::string& path) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
  if (lower.find("openblas") != std::string::npos) return "openblas";
  if (lower.find("mkl") != std::string::npos) return "mkl";
  if (lower.find("blis") != std::string::npos) return "blis";
  // Debian's reference implementation lives in .../blas/libblas.so.3.
  if (lower.find("/blas/libblas") != std::string::npos) return "reference";
  return "unknown";
}

int collect_blas(dl_phdr_info* info, size_t, void* out) {
  auto* found = static_cast<std::string*>(out);
  const std::string name = info->dlpi_name ? info->dlpi_name : "";
  const std::string file = std::filesystem::path(name).filename().string();
  if (file.rfind("libblas.so", 0) == 0 || file.rfind("libopenblas", 0) == 0 || file.rfind("libmkl_rt", 0) == 0 ||
      file.rfind("libblis", 0) == 0) {
    std::error_code ec;
    auto resolved = std::filesystem::canonical(name, ec);
    *found = ec ? name : resolved.string();
    return 1;  // stop at the first BLAS: it is the one symbols resolve to
  }
  return 0;
}

}  // namespace

BlasInfo loaded_blas() {
  BlasInfo info;
  dl_iterate_phdr(collect_blas, &info.library);
  info.kind = info.library.empty() ? "unknown" : classify_blas(info.library);
  return info;
}

void set_threads(int threads) {
  if (threads < 0) throw std::invalid_argument("threads must be 0 (all cores) or positive, got " + std::to_string(threads));
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(threads);
}

int threads() { return torch::get_num_threads(); }

bool native_bfloat16() {
#if defined(__x86_64__) || defined(__i386__)
  if (__builtin_cpu_supports("avx512bf16")) return true;
#if defined(__clang__)
  return false;  // clang (14, the fuzz build's) has no AMX check; AMX-BF16 CPUs have AVX512-BF16 too
#else
  return __builtin_cpu_supports("amx-bf16");
#endif
#else
  return false;
#endif
}

std::string torch_version() {
  return std::to_string(TORCH_VERSION_MAJOR) + "." + std::to_string(TORCH_VERSION_MINOR) + "." +
         std::to_string(TORCH_VERSION_PATCH);
}

}  // namespace flowmotion
