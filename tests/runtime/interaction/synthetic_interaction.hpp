// A synthetic smear / smudge exemplar for interaction tests: a horizontal foreground stroke
// crossing a vertical background band, vectorized with the real geometry code, with an
// operator that is high in Ω and decays along Ψ.
#pragma once

#include "realbrush/runtime/stroke_interaction.hpp"

namespace realbrush::test {

/// Two smear exemplars (a narrow and a wide background band) and one smudge, in memory.
runtime::InteractionIndex syntheticInteractions(const std::string& medium = "synthetic");

}  // namespace realbrush::test
