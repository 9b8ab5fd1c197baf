// Values of mgclient flags that need more than CLI11's conversion.
#pragma once

#include <string>
#include <vector>

namespace mg::client {

// --refine: "512,1024" as one word, as mgrecon takes it (the deprecated
// "512 1024" arrives as two words) -> {512, 1024}; "0" is no refinement.
// False, with `error` naming the word, for a word that is not a list of
// whole numbers >= 0.
bool ParseResolutionList(const std::vector<std::string>& words,
                         std::vector<int>* resolutions, std::string* error);

// --token-file: the bearer token is the file's first line without the
// whitespace around it. False, with `error` saying why, when the file
// cannot be read or holds no token.
bool ReadTokenFile(const std::string& path, std::string* token,
                   std::string* error);

}  // namespace mg::client
