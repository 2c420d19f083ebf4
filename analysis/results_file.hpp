// A small HDF5 writer for analysis.h5: groups, double/int datasets of rank 1 or 2, string
// datasets and attributes. Errors are tumbler::Error naming the file and the object.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tumbler::analysis {

class ResultsFile {
 public:
  explicit ResultsFile(const std::string& path);  // creates (truncates) path
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;
  ~ResultsFile();

  void group(const std::string& name);  // "/a/b": parents must exist
  // rows x cols doubles, row-major (cols = 0: rank 1 of rows elements).
  void write(const std::string& name, const std::vector<double>& data, std::size_t rows, std::size_t cols = 0);
  void write(const std::string& name, const std::vector<double>& data) { write(name, data, data.size()); }
  void write(const std::string& name, const std::vector<std::int64_t>& data);
  void write(const std::string& name, const std::vector<std::string>& data);
  void attribute(const std::string& object, const std::string& name, double value);
  void attribute(const std::string& object, const std::string& name, std::int64_t value);
  void attribute(const std::string& object, const std::string& name, const std::vector<double>& value);
  void attribute(const std::string& object, const std::string& name, const std::string& value);
  void close();

 private:
  std::string path_;
  std::int64_t file_ = -1;
};

}  // namespace tumbler::analysis
