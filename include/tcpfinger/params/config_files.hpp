#pragma once
/// @file config_files.hpp
/// The files a config reads, for the clash checks of every writer (io/files.hpp: CheckOutputs):
/// the command line's commands, the Python module's writes and export-mjcf use this one list.

#include <filesystem>
#include <string>
#include <vector>

#include "tcpfinger/io/files.hpp"
#include "tcpfinger/params/config.hpp"

namespace tcpfinger {

/// Appends the files `config` reads: the config file itself, `config_path` (as `role`, "the input
/// config"; a path that is no file, e.g. "<dict>", is skipped by CheckOutputs), and every CSV it
/// names: each actuator's [input] CSV and the controller's reference and feedforward CSVs, each
/// noted "(of <config_path>)".
void AddConfigInputs(std::vector<FileUse>& inputs, const std::filesystem::path& config_path,
                     const Config& config, const std::string& role = "the input config");

}  // namespace tcpfinger
