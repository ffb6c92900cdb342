// `rayspace slurm LAYOUT -o OUT --parts N`: render on a Slurm cluster as a job
// array of parts and a dependent merge job (apps/slurm_job.h).
#include <iostream>
#include <string>
#include <vector>

#include "apps/slurm_job.h"
#include "cli/command.h"
#include "cli/library.h"

namespace rayspace::cli {
namespace {

void Add(CLI::App& app) {
  auto* job = Keep(apps::SlurmJob());
  auto* partition = Keep(std::string());
  auto* time = Keep(std::string());
  auto* work_dir = Keep(std::string());
  auto* pixel_type = Keep(std::string());
  auto* samples = Keep(int(1));
  app.add_option("layout", job->layout, "Layout JSON (see docs: layout format)")->required();
  app.add_option("-o,--output", job->output, "Final image (PNG 8/16-bit, TIFF 16-bit, EXR)")
      ->required();
  app.add_option("--parts", job->parts, "Array tasks: the output's rows in N bands")->required();
  app.add_option("--partition", *partition, "Slurm partition (sbatch --partition)");
  app.add_option("--time", *time, "Time limit of each job (sbatch --time), e.g. 30:00");
  app.add_option("--sbatch", job->sbatch_args,
                 "More sbatch options for both jobs, one per --sbatch "
                 "(e.g. --sbatch=--cpus-per-task=4 --sbatch=--account=A)");
  app.add_option("--work-dir", *work_dir,
                 "Scripts, logs and parts (default: .OUT.slurm next to OUT; shared filesystem)");
  CLI::Option* samples_option =
      app.add_option("--samples", *samples, "Supersampling per axis, 1-16 (default: the layout's)");
  app.add_option("--pixel-type", *pixel_type, "Output pixel type: uint8, uint16, half, float")
      ->check(CLI::IsMember({"uint8", "uint16", "half", "float"}));
  app.add_flag("--dry-run", job->dry_run, "Print the two job scripts; submit nothing");
  AddCommonOptions(app);
  app.callback([job, partition, time, work_dir, pixel_type, samples, samples_option] {
    if (!partition->empty()) job->partition = *partition;
    if (!time->empty()) job->time = *time;
    if (!work_dir->empty()) job->work_dir = *work_dir;
    if (samples_option->count() > 0) job->supersampling = *samples;
    job->pixel_type = Library().pixel_type_from_name(*pixel_type);
    const apps::SlurmSubmission submission = Library().submit_slurm(*job);
    if (job->dry_run) {
      std::cout << "# " << (submission.work_dir / "render.sbatch").string() << "\n"
                << submission.render_script << "\n# "
                << (submission.work_dir / "merge.sbatch").string()
                << " (sbatch --dependency=afterok:<render job id>)\n"
                << submission.merge_script;
      return;
    }
    std::cout << "render " << submission.render_job_id << " (array 1-" << job->parts << ")\n"
              << "merge " << submission.merge_job_id << " (afterok:" << submission.render_job_id
              << ")\n";
  });
}

const bool registered = RegisterCommand(
    {"slurm", "Render on a Slurm cluster: a job array of parts and a dependent merge job", &Add});

}  // namespace
}  // namespace rayspace::cli
