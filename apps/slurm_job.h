// `rayspace slurm`: one render spread over a Slurm cluster as a job array of
// parts (render/parts.h) and a merge job that runs when every part succeeded.
//
// Work folder (default: OUT's folder / ".<OUT's name>.slurm"):
//   render.sbatch     the job array: task K runs
//                       rayspace render LAYOUT -o part-K-of-N.exr --part K/N
//   merge.sbatch      rayspace merge part-*-of-N.exr -o OUT, submitted with
//                     --dependency=afterok:<array job id>
//   part-K-of-N.exr   the parts (kept after the merge)
//   render-K.log, merge.log   the jobs' output
// Every path in the scripts is absolute, and the rayspace binary is the one
// running this command: the cluster must share the filesystem holding it, the
// layout, its sequence and the work folder (the usual /home or /scratch), and
// the nodes run the same OS image. Each render task uses the CPUs Slurm gives it
// (-j $SLURM_CPUS_PER_TASK, 1 if unset; ask for more with --sbatch=--cpus-per-task=C).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/image_io.h"

namespace rayspace::apps {

struct SlurmJob {
  std::filesystem::path layout;
  std::filesystem::path output;                   // final image (any format render writes)
  int parts = 0;                                  // array tasks, >= 1
  std::optional<std::string> partition;           // sbatch --partition
  std::optional<std::string> time;                // sbatch --time, per job
  std::vector<std::string> sbatch_args;           // more sbatch options, for both jobs
  std::optional<int> supersampling;               // render --samples
  std::optional<io::PixelType> pixel_type;        // merge --pixel-type
  std::optional<std::filesystem::path> work_dir;  // default: see above
  std::filesystem::path rayspace;                 // binary the jobs run; empty: this one
  std::string sbatch = "sbatch";                  // the submit command (PATH lookup)
  bool dry_run = false;                           // write nothing, submit nothing
};

struct SlurmSubmission {
  std::filesystem::path work_dir;
  std::string render_script;  // contents
  std::string merge_script;
  std::string render_job_id;  // empty for a dry run
  std::string merge_job_id;
};

// Checks the layout (InputError naming the file and field), the output name,
// the part count (1 <= N <= the output's rows) and the options, writes both
// scripts into the work folder and submits them: `sbatch --parsable
// render.sbatch`, then `sbatch --parsable --dependency=afterok:ID merge.sbatch`.
// A dry run only builds the scripts. Throws std::runtime_error with sbatch's
// message if it fails (the render array is cancelled with scancel if the merge
// job cannot be submitted).
SlurmSubmission SubmitSlurm(const SlurmJob& job);

}  // namespace rayspace::apps
