// Quoting for /bin/sh. percal starts programs from argv (child_process.h), never through a
// shell; the one command line it writes for a shell, the Slurm batch script, quotes each word
// with ShellQuote, so paths with spaces, quotes or `$` arrive as one unchanged argument (and
// CommandLineText uses it for messages).
#pragma once

#include <string>

namespace percal::common {

// 'word', with each ' written as '\'' (safe for any byte string without NUL).
std::string ShellQuote(const std::string& word);

}  // namespace percal::common
