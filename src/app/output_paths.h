// The commands' output files, checked before any work starts: each can be written, none is the
// same file as another, and none is one of the command's inputs (which writing would destroy).
#pragma once

#include <string>
#include <vector>

namespace geoflow {

// A command-line path with the option that named it ("--out", "--dataset", ...).
struct NamedPath {
  std::string option;
  std::string path;  // "" = not given (skipped)
};

// Throws geoflow::Error naming the option and the path when an output
//  - is a directory, or its folder does not exist, is not a folder, or cannot be written;
//  - is the same file as another output (after resolving links and relative paths);
//  - is the same file as an input file, or an existing file inside an input folder (a dataset:
//    its lists, calibrations and images are all inputs; a new file there is fine).
void check_output_paths(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& input_files,
                        const std::vector<NamedPath>& input_folders);

}  // namespace geoflow
