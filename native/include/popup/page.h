// A book's page, each side in millimetres: what place_on_page (pattern.h)
// and the design file accept.
#pragma once

namespace popup {

constexpr double kMinPageMm = 50.0;
constexpr double kMaxPageMm = 1000.0;

}  // namespace popup
