// Mathematical constants shared by every area (C++17 has no std::numbers).
#pragma once

namespace flowmotion {

constexpr double kPi = 3.14159265358979323846;

}  // namespace flowmotion
