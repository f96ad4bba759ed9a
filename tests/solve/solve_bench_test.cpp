// The solver benchmark's smoke run: rayfold-bench-solve at a tiny size writes the JSON fields
// and the markdown line the benchmark page collects (their values are not checked: speed is no test).

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

TEST(SolveBench, TinyRunWritesItsFigures) {
  const test::ScratchDir dir;
  std::string output;
  const int code = test::run_command(test::program("rayfold-bench-solve").string() +
                                         " --device cpu --validation --rows 3000 --texels 1024 --repeats 2 --out " +
                                         (dir / "out/solve.json").string(),
                                     &output);
  ASSERT_EQ(code, 0) << output;
  const nlohmann::json report = nlohmann::json::parse(read_text_file(dir / "out/solve.json"));
  EXPECT_EQ(report["benchmark"], "solve");
  EXPECT_EQ(report["data_rows"].get<int>(), 2961);  // a 63×47 view of about 3000 pixels
  EXPECT_EQ(report["texels"].get<int>(), 1365);     // 32² with its chain
  for (const char* product : {"multiply", "multiply_transpose"})
    for (const char* field :
         {"seconds", "bytes", "bytes_per_second", "fraction_of_copy", "compulsory_fraction_of_copy"})
      EXPECT_GT(report[product][field].get<double>(), 0.0) << product << "." << field;
  EXPECT_GT(report["copy"]["bytes_per_second"].get<double>(), 0.0);
  // The host solver's products over the same system: M's entries, and Mᵀ with a row per texel.
  const nlohmann::json& host = report["host"];
  EXPECT_EQ(host["multiply"]["nonzeros"], report["multiply"]["nonzeros"]);
  EXPECT_EQ(host["multiply_transpose"]["nonzeros"], report["multiply"]["nonzeros"]);
  EXPECT_EQ(host["multiply_transpose"]["rows"].get<int>(), 1365);
  for (const char* product : {"multiply", "multiply_transpose"})
    for (const char* field : {"fraction_of_copy", "compulsory_fraction_of_copy"})
      EXPECT_GT(host[product][field].get<double>(), 0.0) << product << "." << field;
  EXPECT_GT(host["copy"]["bytes_per_second"].get<double>(), 0.0);
  EXPECT_GT(report["stream"]["fraction_of_copy"].get<double>(), 0.0);
  EXPECT_GT(report["cg"]["iterations"].get<int>(), 0);
  EXPECT_LE(report["cg"]["relative_residual"].get<double>(), report["cg"]["tolerance"].get<double>());
  EXPECT_TRUE(report["cg"]["used_normal_matrix"].is_boolean());
  const std::string line = read_text_file(dir / "out/solve.md");
  EXPECT_EQ(line.rfind("| ", 0), 0u) << line;
  EXPECT_NE(line.find("CG iterations"), std::string::npos) << line;
}

}  // namespace
}  // namespace rayfold
