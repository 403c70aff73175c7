// Reading a whole file into memory, the counterpart of atomic_file.h's writes. Bytes are read
// as they are (binary mode: no newline translation). A file that cannot be opened throws
// std::runtime_error naming it.
#pragma once

#include <filesystem>
#include <string>

namespace percal::common {

std::string ReadFileContents(const std::filesystem::path& path);

}  // namespace percal::common
