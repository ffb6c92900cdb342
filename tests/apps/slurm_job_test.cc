// rayspace slurm (apps/slurm_job.h): the scripts of a dry run, the submission
// order and dependency through a stand-in sbatch that records its arguments,
// and bad options. The real cluster run is scripts/slurm_test.sh (ctest label
// slurm).
#include "apps/slurm_job.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <stdexcept>

#include "base/error.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("rayspace_slurm_job_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Read(const fs::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// A layout of 40x30 (never rendered here) over a one-view sequence file.
fs::path MakeLayout(const fs::path& dir) {
  WriteText(dir / "views.json", R"({"version": 1, "kind": "flight_path", "views": []})");
  WriteText(dir / "layout.json", R"({"version": 1, "sequence": "views.json",
    "output": {"width": 40, "height": 30},
    "fragments": [{"source": {"view": "000000"}}]})");
  return dir / "layout.json";
}

SlurmJob Job(const fs::path& dir) {
  SlurmJob job;
  job.layout = MakeLayout(dir);
  job.output = dir / "out" / "final.png";
  job.parts = 3;
  job.rayspace = "/opt/rayspace/bin/rayspace";
  job.partition = "render";
  job.time = "20:00";
  job.sbatch_args = {"--account=vision", "--cpus-per-task=4"};
  job.supersampling = 2;
  job.pixel_type = io::PixelType::kUint16;
  return job;
}

TEST(SlurmJob, DryRunShowsTheArrayAndTheMergeAndWritesNothing) {
  const fs::path dir = TempDir("dry");
  SlurmJob job = Job(dir);
  job.dry_run = true;
  const SlurmSubmission s = SubmitSlurm(job);
  EXPECT_EQ(s.work_dir, dir / "out" / ".final.png.slurm");
  EXPECT_TRUE(s.render_job_id.empty());
  for (const std::string* script : {&s.render_script, &s.merge_script}) {
    EXPECT_EQ(script->rfind("#!/bin/bash\n", 0), 0u);
    for (const char* line : {"#SBATCH --partition=render\n", "#SBATCH --time=20:00\n",
                             "#SBATCH --account=vision\n", "#SBATCH --cpus-per-task=4\n"}) {
      EXPECT_NE(script->find(line), std::string::npos) << line << " in\n" << *script;
    }
  }
  const std::string work = s.work_dir.string();
  EXPECT_NE(s.render_script.find("#SBATCH --array=1-3\n"), std::string::npos);
  EXPECT_NE(s.render_script.find("'/opt/rayspace/bin/rayspace' render '" +
                                 (dir / "layout.json").string() + "' -o '" + work +
                                 "/part-'\"$k\"'-of-3.exr' --part \"$k/3\" --samples 2 -j "
                                 "\"${SLURM_CPUS_PER_TASK:-1}\""),
            std::string::npos)
      << s.render_script;
  EXPECT_EQ(s.merge_script.find("--array"), std::string::npos);
  EXPECT_NE(s.merge_script.find("merge '" + work + "/part-1-of-3.exr' '" + work +
                                "/part-2-of-3.exr' '" + work + "/part-3-of-3.exr' -o '" +
                                (dir / "out" / "final.png").string() + "' --pixel-type uint16"),
            std::string::npos)
      << s.merge_script;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(SlurmJob, SubmitsTheArrayThenTheMergeAfterIt) {
  const fs::path dir = TempDir("submit");
  // Stand-in sbatch: logs its arguments, answers with the next job id.
  const fs::path sbatch = dir / "sbatch";
  WriteText(sbatch, "#!/bin/sh\necho \"$@\" >> " + (dir / "calls.txt").string() + "\nn=$(wc -l < " +
                        (dir / "calls.txt").string() + ")\necho \"$((100 + n));cluster\"\n");
  ::chmod(sbatch.c_str(), 0755);
  SlurmJob job = Job(dir);
  job.sbatch = sbatch.string();
  const SlurmSubmission s = SubmitSlurm(job);
  EXPECT_EQ(s.render_job_id, "101");
  EXPECT_EQ(s.merge_job_id, "102");
  const std::string work = s.work_dir.string();
  EXPECT_EQ(Read(dir / "calls.txt"), "--parsable " + work +
                                         "/render.sbatch\n--parsable "
                                         "--dependency=afterok:101 " +
                                         work + "/merge.sbatch\n");
  EXPECT_EQ(Read(s.work_dir / "render.sbatch"), s.render_script);
  EXPECT_EQ(Read(s.work_dir / "merge.sbatch"), s.merge_script);

  // An sbatch that refuses: its message, as a runtime failure.
  WriteText(sbatch, "#!/bin/sh\necho 'sbatch: error: invalid partition specified' >&2\nexit 1\n");
  try {
    SubmitSlurm(job);
    ADD_FAILURE() << "no error";
  } catch (const InputError&) {
    ADD_FAILURE() << "not an input error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("invalid partition specified"), std::string::npos)
        << error.what();
  }
  job.sbatch = (dir / "no_such_sbatch").string();
  EXPECT_THROW(SubmitSlurm(job), std::runtime_error);
  fs::remove_all(dir);
}

TEST(SlurmJob, BadOptionsAreInputErrors) {
  const fs::path dir = TempDir("bad");
  const auto expect_input_error = [&](const SlurmJob& job, const std::string& expected) {
    try {
      SubmitSlurm(job);
      ADD_FAILURE() << "no error for " << expected;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  };
  SlurmJob job = Job(dir);
  job.parts = 0;
  expect_input_error(job, "--parts");
  job.parts = 31;  // the output has 30 rows
  expect_input_error(job, "at most 30 parts");
  job = Job(dir);
  job.output = dir / "final.jpg";
  expect_input_error(job, "JPEG");
  job = Job(dir);
  job.time = "20 00";
  expect_input_error(job, "--time");
  job = Job(dir);
  job.sbatch_args = {"account=vision"};
  expect_input_error(job, "--sbatch");
  job = Job(dir);
  job.layout = dir / "missing.json";
  expect_input_error(job, "missing.json");
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps
