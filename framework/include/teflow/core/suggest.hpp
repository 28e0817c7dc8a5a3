// teflow/core/suggest.hpp — "did you mean" suggestions for misspelled names and keys.
#pragma once

#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

/// Edit distance with insert, delete, substitute and swap of adjacent characters, each costing 1
/// (optimal string alignment).
TEFLOW_API std::size_t EditDistance(const std::string& a, const std::string& b);

/// The candidate closest to `word`, or "" when none is close enough to be a plausible typo
/// (distance <= max(1, |word| / 3), or one is a prefix of the other).
TEFLOW_API std::string ClosestMatch(const std::string& word,
                                    const std::vector<std::string>& candidates);

/// "a, b, c" — the candidates joined for messages; "(none)" when empty.
TEFLOW_API std::string JoinNames(const std::vector<std::string>& names,
                                 const std::string& sep = ", ");

/// " (did you mean 'x'?)" when ClosestMatch finds one, else "".
TEFLOW_API std::string DidYouMean(const std::string& word,
                                  const std::vector<std::string>& candidates);

}  // namespace teflow
