#pragma once
/// @file mat.hpp
/// MATLAB MAT-files (written with matio, Debian's libmatio-dev), for `simulate -o OUT.mat`,
/// `fit --report FIT.mat`, `sweep -o SWEEP.mat` and `sensitivity -o S.mat`. Two formats:
/// version 5 (the default: MATLAB, Octave and scipy.io.loadmat read it; zlib-compressed
/// numeric variables) and version 7.3 (HDF5, for variables over 2 GB; h5py reads it).
/// docs/output.md describes the variables of each file.
///
/// Variable names are valid MATLAB identifiers (MatVariableName): an output column name such as
/// `q1` or `E_kin` is one already; a config path such as `finger.stiffness[0]` becomes
/// `finger_stiffness_0`. Each file also holds the original names, so nothing is lost.

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tcpfinger/io/files.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger {

enum class MatFormat {
  kV5,   ///< MAT version 5 (MATLAB 5 to 7.2, Octave, scipy.io.loadmat)
  kV73,  ///< MAT version 7.3, an HDF5 file (MATLAB R2006b on, h5py)
};

/// "5" or "7.3"; throws InputError "<what> <text>: expected 5 or 7.3" otherwise.
MatFormat ParseMatFormat(const std::string& text, const std::string& what);
/// "5" or "7.3".
const char* MatFormatName(MatFormat format);

/// True if the file name ends in ".mat" (any case): the commands then write a MAT-file.
bool IsMatPath(const std::filesystem::path& path);

/// A valid MATLAB variable name for `name`: every run of characters other than ASCII letters,
/// digits and '_' becomes one '_' (a trailing one is dropped: "finger.stiffness[0]" ->
/// "finger_stiffness_0"); a name that does not then start with a letter gets the prefix "x"
/// ("2nd" -> "x2nd", "" -> "x"); a MATLAB keyword gets a trailing '_' ("end" -> "end_"); names
/// longer than 63 characters (namelengthmax) are cut to 63.
std::string MatVariableName(const std::string& name);

/// MatVariableName of each name, made unique among themselves and against `taken` (names the
/// file uses for other variables): a repeat gets "_2", "_3", ... (cut to fit 63 characters).
std::vector<std::string> MatVariableNames(const std::vector<std::string>& names,
                                          const std::vector<std::string>& taken = {});

/// The variables of one MAT-file being written (WriteMatFile makes it and hands it to the
/// caller's `fill`). Every method throws InputError naming the output if matio refuses the
/// variable, and std::invalid_argument for a name that is not a valid MATLAB identifier or is
/// used twice (a bug in the caller, not bad input).
class MatWriter {
 public:
  ~MatWriter();
  MatWriter(const MatWriter&) = delete;
  MatWriter& operator=(const MatWriter&) = delete;

  /// An n x 1 double column vector.
  void Vector(const std::string& name, std::span<const double> values);
  /// A rows x cols double matrix.
  void Matrix(const std::string& name, const Eigen::MatrixXd& m);
  /// A 1 x 1 double.
  void Scalar(const std::string& name, double value);
  /// A 1 x n char row vector (UTF-8 in, UTF-16 code units in the file, as MATLAB keeps text).
  void String(const std::string& name, const std::string& text);
  /// An n x 1 cell array of char row vectors.
  void Strings(const std::string& name, const std::vector<std::string>& texts);

  struct Impl;

 private:
  explicit MatWriter(std::unique_ptr<Impl> impl);
  friend struct MatFileWriting;
  std::unique_ptr<Impl> impl_;
};

/// Writes the MAT-file `path` whole or not at all, as every output (io/files.hpp): `fill`
/// writes its variables; the file is closed (checked), read back with matio and compared with
/// what was written (names, classes, sizes and a SHA-256 of every variable's values), and only
/// then goes into `outputs` (put in place by its Commit, with the other outputs of the command;
/// the overload without `outputs` commits it alone). matio reports no failed write of a
/// version 5 file, so that is written into memory (a memfd) and copied out with every write and
/// the close checked; HDF5 (version 7.3) needs a file by name and cannot be relied on after a
/// failed write (it may crash, or report "infinite loop closing library" at exit), so a 7.3
/// file is written and read back in a child process, into the temporary beside the output.
/// Throws InputError "<path>: write failed (<reason>)"; an exception of `fill` comes out as it
/// was thrown (InputError, std::invalid_argument, other std::exception as std::runtime_error).
/// `hdf5_in_child = false` writes a 7.3 file in this process (for the fuzz target, whose
/// coverage a child would not report; only where the disk cannot fill up).
void WriteMatFile(OutputSet& outputs, const std::filesystem::path& path, MatFormat format,
                  const std::function<void(MatWriter&)>& fill, bool hdf5_in_child = true);
void WriteMatFile(const std::filesystem::path& path, MatFormat format,
                  const std::function<void(MatWriter&)>& fill);

/// A run as a MAT-file: every output column as an n x 1 vector named by MatVariableName (the
/// CSV names are valid MATLAB names already), `column_names` and `column_units` (cells, in CSV
/// order, with the CSV names), `variable_names` (the MAT names in the same order) and
/// `run_record` (the run record text, as OUT.config.toml holds it).
void WriteMatTable(const std::filesystem::path& path, const Table& table,
                   const std::string& run_record, MatFormat format);
/// The same, as one of `outputs` (put in place by its Commit); `hdf5_in_child` as for
/// WriteMatFile.
void WriteMatTable(OutputSet& outputs, const std::filesystem::path& path, const Table& table,
                   const std::string& run_record, MatFormat format, bool hdf5_in_child = true);

}  // namespace tcpfinger
