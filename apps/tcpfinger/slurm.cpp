// A plan's runs as a Slurm job array (slurm.hpp).
#include "slurm.hpp"

#include <fmt/format.h>

#include <sys/wait.h>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <string_view>

#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/results/mat.hpp"

namespace tcpfinger::cli {

namespace fs = std::filesystem;

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

void SlurmArgs::Add(CLI::App* cmd) {
  cmd->add_option("--slurm", dir,
                  "Write a Slurm job array for the runs into DIR (run.sbatch, merge.sbatch, "
                  "submit.sh; docs/analysis.md) instead of running them");
  options.push_back(cmd->add_option("--tasks", tasks,
                                    "With --slurm: array tasks K, each one shard (default: "
                                    "the number of runs, at most 100)")
                        ->check(IntegerIn(1, kMaxSlurmTasks)));
  options.push_back(cmd->add_option("--max-running", max_running,
                                    "With --slurm: at most M tasks at once (sbatch --array=...%M)")
                        ->check(IntegerIn(1, kMaxSlurmTasks)));
  options.push_back(cmd->add_option("--partition", partition,
                                    "With --slurm: the partition (sbatch --partition)"));
  options.push_back(cmd->add_option(
      "--time", time,
      "With --slurm: each task's time limit, HH:MM:SS or D-HH:MM:SS (sbatch --time)"));
  options.push_back(cmd->add_flag("--submit", submit,
                                  "With --slurm: submit the scripts with sbatch and print the job "
                                  "ids"));
}

namespace {

// Letters, digits, '_', '.', '-' (checked by hand: std::regex trips GCC 12's
// -Wmaybe-uninitialized under the sanitizers, which CI builds with -Werror).
bool IsPartitionName(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '.' || c == '-';
  });
}

// [D-]H:MM:SS or [D-]HH:MM:SS, D one or more digits.
bool IsSlurmTime(const std::string& s) {
  const auto digits = [](std::string_view v) {
    return !v.empty() && std::all_of(v.begin(), v.end(), [](char c) {
      return std::isdigit(static_cast<unsigned char>(c)) != 0;
    });
  };
  std::string_view v(s);
  if (const auto dash = v.find('-'); dash != std::string_view::npos) {
    if (!digits(v.substr(0, dash))) return false;
    v.remove_prefix(dash + 1);
  }
  const auto c1 = v.find(':');
  if (c1 == std::string_view::npos || c1 < 1 || c1 > 2) return false;
  const std::string_view rest = v.substr(c1 + 1);
  return digits(v.substr(0, c1)) && rest.size() == 5 && rest[2] == ':' &&
         digits(rest.substr(0, 2)) && digits(rest.substr(3, 2));
}

}  // namespace

void SlurmArgs::Check(const char* command, bool sharded, const std::string& out,
                      bool csv_only) const {
  if (!enabled()) {
    for (const CLI::Option* o : options)
      if (o->count() > 0)
        throw InputError(fmt::format("{}: {} needs --slurm DIR", command, o->get_name()));
    return;
  }
  if (sharded)
    throw InputError(fmt::format(
        "{}: --slurm and --shard: choose one (--slurm makes the shards, one per task)", command));
  if (out.empty())
    throw InputError(fmt::format(
        "{}: --slurm needs -o OUT.csv (where the merge job writes the table)", command));
  if (csv_only && (IsMatPath(out) || IsInPlaceOutput(out)))
    throw InputError(fmt::format(
        "{}: --slurm -o {}: expected a CSV file (merge-shards writes CSV; convert it after)",
        command, out));
  if (!partition.empty() && !IsPartitionName(partition))
    throw InputError(
        fmt::format("{}: --partition '{}': expected a partition name (letters, "
                    "digits, '_', '.', '-')",
                    command, partition));
  if (!time.empty() && !IsSlurmTime(time))
    throw InputError(fmt::format("{}: --time '{}': expected HH:MM:SS or D-HH:MM:SS (e.g. 01:30:00)",
                                 command, time));
}

namespace {

std::string Directives(const SlurmArgs& s, const std::string& name, const std::string& log) {
  std::string d = fmt::format("#SBATCH --job-name={}\n#SBATCH --output={}\n", name, log);
  if (!s.partition.empty()) d += fmt::format("#SBATCH --partition={}\n", s.partition);
  if (!s.time.empty()) d += fmt::format("#SBATCH --time={}\n", s.time);
  return d;
}

}  // namespace

void WriteSlurmPlan(const SlurmArgs& slurm, const SlurmPlan& plan) {
  const std::string& cmd = plan.command;
  const long runs = plan.runs;
  if (runs < 1) throw InputError(fmt::format("{} --slurm: the plan has no runs", cmd));
  const int tasks = slurm.tasks > 0 ? slurm.tasks : static_cast<int>(std::min<long>(runs, 100));
  if (tasks > runs)
    throw InputError(
        fmt::format("{}: --tasks {}: expected at most the plan's {} runs", cmd, tasks, runs));
  const fs::path cwd = fs::current_path();
  const fs::path dir = fs::absolute(slurm.dir).lexically_normal();
  const fs::path shards = dir / "shards", logs = dir / "logs";
  // the scripts quote every path, but the merge job's message names them inside double quotes
  for (const fs::path& p : {cwd, dir})
    if (p.string().find_first_of("\"$`\\\n") != std::string::npos)
      throw InputError(fmt::format(
          "{} --slurm: the folder {} has a character the scripts cannot name (\", $, `, \\ or a "
          "line break): choose another",
          cmd, p.string()));
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(fmt::format("{}: --slurm {}: not a folder", cmd, slurm.dir));
  if (fs::is_directory(shards, ec))
    for (const auto& e : fs::directory_iterator(shards, ec))
      if (e.path().extension() == ".csv")
        throw InputError(fmt::format(
            "{}: --slurm {}: {} holds shards of an earlier plan ({}): remove them or choose "
            "another folder",
            cmd, slurm.dir, shards.string(), e.path().filename().string()));
  fs::create_directories(shards);
  fs::create_directories(logs);
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  auto shard_file = [&](const std::string& task) {
    return (shards / "shard_").string() + task + ".csv";
  };
  std::string command = ShellQuote(exe.string()) + " " + cmd;
  for (const std::string& a : plan.args) command += " " + ShellQuote(a);

  // run.sbatch: task k of 0 .. K-1 runs shard k + 1 of K
  std::string array = fmt::format("0-{}", tasks - 1);
  if (slurm.max_running > 0) array += fmt::format("%{}", slurm.max_running);
  const std::string run_script = fmt::format(
      "#!/bin/bash\n"
      "# tcpfinger {cmd}: {runs} runs in {tasks} array tasks (written by: {line})\n"
      "{directives}"
      "#SBATCH --array={array}\n"
      "#SBATCH --cpus-per-task={threads}\n"
      "set -euo pipefail\n"
      "task=${{SLURM_ARRAY_TASK_ID:?'run by sbatch (a job array), or by hand: "
      "SLURM_ARRAY_TASK_ID=<0..{last}> bash {self}'}}\n"
      "if ! [[ $task =~ ^[0-9]+$ ]] || (( task > {last} )); then\n"
      "  echo \"error: {self}: SLURM_ARRAY_TASK_ID=$task: expected 0 to {last}\" >&2\n"
      "  exit 2\n"
      "fi\n"
      "cd {cwd}\n"
      "exec {command} --threads {threads} --shard $((task + 1))/{tasks} {shard_option} "
      "{shards}/shard_$task.csv\n",
      fmt::arg("cmd", cmd), fmt::arg("runs", runs), fmt::arg("tasks", tasks),
      fmt::arg("line", CommandLine()),
      fmt::arg("directives",
               Directives(slurm, "tcpfinger-" + cmd, (logs / "task_%a.out").string())),
      fmt::arg("array", array), fmt::arg("threads", plan.threads), fmt::arg("last", tasks - 1),
      fmt::arg("self", (dir / "run.sbatch").string()), fmt::arg("cwd", ShellQuote(cwd.string())),
      fmt::arg("command", command), fmt::arg("shards", ShellQuote(shards.string())),
      fmt::arg("shard_option", plan.shard_option));

  // merge.sbatch: every shard there, else the missing tasks named; then merge-shards (and with
  // plan.finish the command on the merged run table)
  const std::string merged = plan.finish.empty() ? plan.out : (dir / "runs.csv").string();
  std::string finish;
  if (!plan.finish.empty()) {
    finish = " || exit $?\nexec " + command + " --from-runs " + ShellQuote(merged);
    for (const std::string& a : plan.finish) finish += " " + ShellQuote(a);
  }
  std::string shard_list;
  for (int t = 0; t < tasks; ++t) shard_list += " " + ShellQuote(shard_file(std::to_string(t)));
  const std::string merge_script = fmt::format(
      "#!/bin/bash\n"
      "# tcpfinger {cmd}: the {tasks} shards of run.sbatch merged into {out}\n"
      "{directives}"
      "set -uo pipefail\n"
      "cd {cwd}\n"
      "missing=()\n"
      "for task in $(seq 0 {last}); do\n"
      "  [ -f {shards}/shard_$task.csv ] || missing+=(\"$task\")\n"
      "done\n"
      "if (( ${{#missing[@]}} > 0 )); then\n"
      "  list=$(IFS=,; echo \"${{missing[*]}}\")\n"
      "  echo \"error: tcpfinger {cmd}: ${{#missing[@]}} of {tasks} task(s) did not finish: $list "
      "(no {shards_text}/shard_<task>.csv; see {logs_text}/task_<task>.out); rerun them with "
      "sbatch --array=$list {run_text} (or SLURM_ARRAY_TASK_ID=<task> bash {run_text}), then bash "
      "{self}\" >&2\n"
      "  exit 1\n"
      "fi\n"
      "{merge}{exe} merge-shards -o {merged_q}{shard_list}{finish}\n",
      fmt::arg("cmd", cmd), fmt::arg("tasks", tasks), fmt::arg("out", plan.out),
      fmt::arg("directives",
               Directives(slurm, "tcpfinger-" + cmd + "-merge", (logs / "merge.out").string())),
      fmt::arg("cwd", ShellQuote(cwd.string())), fmt::arg("last", tasks - 1),
      fmt::arg("shards", ShellQuote(shards.string())), fmt::arg("shards_text", shards.string()),
      fmt::arg("logs_text", logs.string()), fmt::arg("run_text", (dir / "run.sbatch").string()),
      fmt::arg("self", (dir / "merge.sbatch").string()), fmt::arg("exe", ShellQuote(exe.string())),
      fmt::arg("merge", finish.empty() ? "exec " : ""), fmt::arg("merged_q", ShellQuote(merged)),
      fmt::arg("shard_list", shard_list), fmt::arg("finish", finish));

  // submit.sh: the array, then the merge once every task succeeded (a failed task cancels it)
  const std::string submit_script = fmt::format(
      "#!/bin/bash\n"
      "# submits run.sbatch and merge.sbatch; prints the two job ids\n"
      "set -euo pipefail\n"
      "cd {cwd}\n"
      "run=$(sbatch --parsable {run})\n"
      "run=${{run%%;*}}\n"
      "merge=$(sbatch --parsable --dependency=afterok:$run --kill-on-invalid-dep=yes {merge})\n"
      "merge=${{merge%%;*}}\n"
      "echo \"$run $merge\"\n",
      fmt::arg("cwd", ShellQuote(cwd.string())),
      fmt::arg("run", ShellQuote((dir / "run.sbatch").string())),
      fmt::arg("merge", ShellQuote((dir / "merge.sbatch").string())));

  OutputSet set;
  set.Add(dir / "run.sbatch", run_script);
  set.Add(dir / "merge.sbatch", merge_script);
  set.Add(dir / "submit.sh", submit_script);
  set.Commit();
  for (const char* f : {"run.sbatch", "merge.sbatch", "submit.sh"})
    fs::permissions(dir / f, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add,
                    ec);

  if (!slurm.submit) {
    WriteStdout(
        fmt::format("{}: {} runs in {} Slurm array tasks: wrote {}/run.sbatch, "
                    "merge.sbatch and submit.sh; submit with: bash {}/submit.sh\n",
                    cmd, runs, tasks, dir.string(), dir.string()));
    return;
  }
  const std::string call = "bash " + ShellQuote((dir / "submit.sh").string());
  FILE* p = popen(call.c_str(), "r");
  if (p == nullptr) throw ToolError(fmt::format("{} --submit: cannot run {}", cmd, call));
  std::string ids;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p) != nullptr) ids += buf;
  const int status = pclose(p);
  while (!ids.empty() && (ids.back() == '\n' || ids.back() == '\r')) ids.pop_back();
  const std::size_t space = ids.find(' ');
  if (status != 0 || space == std::string::npos)
    throw ToolError(fmt::format(
        "{} --submit: sbatch failed (exit {}){}: the scripts are in {}; submit them with bash "
        "{}/submit.sh (sbatch comes with Debian's slurm-client)",
        cmd, WIFEXITED(status) ? WEXITSTATUS(status) : -1, ids.empty() ? "" : ": " + ids,
        dir.string(), dir.string()));
  WriteStdout(fmt::format("{}: submitted job array {} ({} tasks) and merge job {} (into {})\n", cmd,
                          ids.substr(0, space), tasks, ids.substr(space + 1), plan.out));
}

}  // namespace tcpfinger::cli
