// Quoting for /bin/sh: every command line percal hands to a shell (std::system, popen, the
// Slurm batch script) quotes each word with ShellQuote, so paths with spaces, quotes or `$`
// arrive as one unchanged argument.
#pragma once

#include <string>

namespace percal::common {

// 'word', with each ' written as '\'' (safe for any byte string without NUL).
std::string ShellQuote(const std::string& word);

}  // namespace percal::common
