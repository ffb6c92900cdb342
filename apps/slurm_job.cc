#include "apps/slurm_job.h"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "base/error.h"
#include "io/atomic_file.h"
#include "mosaic/io/layout_json.h"
#include "render/parts.h"
#include "render/tiler.h"

extern char** environ;

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;

// 'text' for a POSIX shell.
std::string Quote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

struct ProcessResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs argv (PATH lookup) and collects its stdout and stderr.
ProcessResult Run(const std::vector<std::string>& argv) {
  int out_pipe[2], err_pipe[2];
  if (::pipe(out_pipe) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  if (::pipe(err_pipe) != 0) {
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, out_pipe[0]);
  posix_spawn_file_actions_addclose(&actions, err_pipe[0]);
  std::vector<char*> args;
  for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  ProcessResult result;
  if (spawned != 0) {
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    throw std::runtime_error(argv[0] + ": cannot run (" + std::strerror(spawned) +
                             "; is Slurm installed and on PATH?)");
  }
  std::array<pollfd, 2> fds = {pollfd{out_pipe[0], POLLIN, 0}, pollfd{err_pipe[0], POLLIN, 0}};
  std::array<std::string*, 2> sinks = {&result.out, &result.err};
  int open_pipes = 2;
  char buffer[4096];
  while (open_pipes > 0) {
    if (::poll(fds.data(), fds.size(), -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      const ssize_t n = ::read(fds[i].fd, buffer, sizeof(buffer));
      if (n > 0) {
        sinks[i]->append(buffer, static_cast<size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_pipes;
      }
    }
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

std::string OneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  for (char& c : text) {
    if (c == '\n') c = ' ';
  }
  return text;
}

// sbatch --parsable prints "ID" or "ID;CLUSTER".
std::string Submit(const SlurmJob& job, const std::vector<std::string>& options,
                   const fs::path& script) {
  std::vector<std::string> argv = {job.sbatch, "--parsable"};
  argv.insert(argv.end(), options.begin(), options.end());
  argv.push_back(script.string());
  const ProcessResult result = Run(argv);
  std::string id = result.out.substr(0, result.out.find_first_of(";\n"));
  const bool numeric = !id.empty() && id.find_first_not_of("0123456789") == std::string::npos;
  if (result.exit_code != 0 || !numeric) {
    throw std::runtime_error(job.sbatch + " " + script.string() + ": exit " +
                             std::to_string(result.exit_code) + ": " +
                             OneLine(result.err.empty() ? result.out : result.err));
  }
  return id;
}

std::string Header(const SlurmJob& job, const std::string& name) {
  std::ostringstream out;
  out << "#!/bin/bash\n";
  out << "#SBATCH --job-name=" << name << "\n";
  if (job.partition) out << "#SBATCH --partition=" << *job.partition << "\n";
  if (job.time) out << "#SBATCH --time=" << *job.time << "\n";
  for (const std::string& arg : job.sbatch_args) out << "#SBATCH " << arg << "\n";
  return out.str();
}

}  // namespace

SlurmSubmission SubmitSlurm(const SlurmJob& job) {
  // --- Everything checkable before a file is written.
  if (job.parts < 1)
    throw InputError("--parts: expected at least 1, got " + std::to_string(job.parts));
  if (job.output.empty()) throw InputError("-o: an output image is required");
  render::RenderFiles files;
  files.image = job.output;
  files.image_type = job.pixel_type;
  render::CheckRenderFiles(files);
  if (job.supersampling && (*job.supersampling < 1 || *job.supersampling > 16)) {
    throw InputError("--samples: must be in 1..16, got " + std::to_string(*job.supersampling));
  }
  const auto check_word = [](const std::optional<std::string>& text, const char* option) {
    if (text && (text->empty() || text->find_first_of(" \t\n'\"") != std::string::npos)) {
      throw InputError(std::string(option) + ": expected one word, got \"" + *text + "\"");
    }
  };
  check_word(job.partition, "--partition");
  check_word(job.time, "--time");
  for (const std::string& arg : job.sbatch_args) {
    if (arg.rfind("-", 0) != 0 || arg.find('\n') != std::string::npos) {
      throw InputError("--sbatch: expected an sbatch option such as --account=NAME, got \"" + arg +
                       "\"");
    }
  }
  const mosaic::Layout layout = mosaic::LoadLayout(job.layout);
  if (job.parts > layout.height) {
    throw InputError("--parts: the output of " + job.layout.string() + " has " +
                     std::to_string(layout.height) + " rows, so at most " +
                     std::to_string(layout.height) + " parts");
  }
  const fs::path layout_file = fs::absolute(job.layout).lexically_normal();
  const fs::path output = fs::absolute(job.output).lexically_normal();
  const fs::path work = job.work_dir
                            ? fs::absolute(*job.work_dir).lexically_normal()
                            : output.parent_path() / ("." + output.filename().string() + ".slurm");
  const fs::path binary =
      job.rayspace.empty() ? fs::read_symlink("/proc/self/exe") : fs::absolute(job.rayspace);
  const std::string n = std::to_string(job.parts);
  auto part_file = [&](const std::string& k) { return work / ("part-" + k + "-of-" + n + ".exr"); };

  SlurmSubmission submission;
  submission.work_dir = work;
  {
    std::ostringstream out;
    out << Header(job, "rayspace-render");
    out << "#SBATCH --array=1-" << n << "\n";
    out << "#SBATCH --output=" << (work / "render-%a.log").string() << "\n";
    out << "set -euo pipefail\n";
    out << "k=$SLURM_ARRAY_TASK_ID\n";
    out << "exec " << Quote(binary.string()) << " render " << Quote(layout_file.string()) << " -o "
        << Quote((work / "part-").string()) << "\"$k\"" << Quote("-of-" + n + ".exr")
        << " --part \"$k/" << n << "\"";
    if (job.supersampling) out << " --samples " << *job.supersampling;
    out << " -j \"${SLURM_CPUS_PER_TASK:-1}\" -q\n";
    submission.render_script = out.str();
  }
  {
    std::ostringstream out;
    out << Header(job, "rayspace-merge");
    out << "#SBATCH --output=" << (work / "merge.log").string() << "\n";
    out << "set -euo pipefail\n";
    out << "exec " << Quote(binary.string()) << " merge";
    for (int k = 1; k <= job.parts; ++k) out << " " << Quote(part_file(std::to_string(k)).string());
    out << " -o " << Quote(output.string());
    if (job.pixel_type) out << " --pixel-type " << io::PixelTypeName(*job.pixel_type);
    out << " -q\n";
    submission.merge_script = out.str();
  }
  if (job.dry_run) return submission;

  io::EnsureDirectory(work);
  const fs::path render_script = work / "render.sbatch";
  const fs::path merge_script = work / "merge.sbatch";
  io::WriteTextFileAtomic(render_script, submission.render_script);
  io::WriteTextFileAtomic(merge_script, submission.merge_script);
  submission.render_job_id = Submit(job, {}, render_script);
  try {
    submission.merge_job_id =
        Submit(job, {"--dependency=afterok:" + submission.render_job_id}, merge_script);
  } catch (...) {
    try {
      Run({"scancel", submission.render_job_id});  // no parts without their merge
    } catch (...) {
    }
    throw;
  }
  return submission;
}

}  // namespace rayspace::apps
