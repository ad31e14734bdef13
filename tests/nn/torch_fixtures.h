// Networks exported from PyTorch by train/export_nn.py (random weights,
// randomised batch-norm statistics), each with a seeded input and PyTorch's
// output for it. Made once per test binary, in its scratch area.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <unistd.h>
#include <vector>

namespace sparseface::nn::test {

struct TorchFixture {
  std::filesystem::path model, input, expected;
};

inline std::vector<float> read_floats(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  const auto bytes = static_cast<std::size_t>(file.tellg());
  std::vector<float> v(bytes / sizeof(float));
  file.seekg(0);
  file.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
  return v;
}

// name: "drnet" (ResNet-18 half width, 6 x 64 x 64, input in +-100 mm with
// input scale 0.01, fc 512 -> 7) or "frnet" (1 x 64 x 64, half width,
// 512-d L2-normalised embedding).
inline const TorchFixture& torch_fixture(const std::string& name) {
  static std::map<std::string, TorchFixture> made;
  if (auto it = made.find(name); it != made.end()) return it->second;
  // One directory per process: CTest may run several of these binaries at once.
  const std::filesystem::path dir =
      std::filesystem::path(SPARSEFACE_TEST_TMP) / "nn" / ("torch." + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  TorchFixture f{dir / (name + ".sfnn"), dir / (name + ".in"), dir / (name + ".out")};
  const std::string args = name == "drnet" ? "--in-channels 6 --width 32 --size 64 --input-scale 0.01 --input-range 100 --seed 11"
                                           : "--in-channels 1 --width 32 --size 64 --embedding --seed 12";
  const std::string cmd = std::string(SPARSEFACE_TORCH_PYTHON) + " " + SPARSEFACE_SOURCE_DIR + "/train/export_nn.py " +
                          args + " -o " + f.model.string() + " --write-input " + f.input.string() +
                          " --write-output " + f.expected.string() + " > /dev/null";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return made.emplace(name, f).first->second;
}

}  // namespace sparseface::nn::test
