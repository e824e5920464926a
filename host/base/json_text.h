// Numbers as vkpick writes them, in messages and in JSON output: the shortest decimal that
// reads back to the same value ("0.1", not "0.10000000000000001" or "0.100000001").
#ifndef VKPICK_HOST_BASE_JSON_TEXT_H
#define VKPICK_HOST_BASE_JSON_TEXT_H

#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace vkpick {

// The shortest decimal of v as std::to_chars writes it: "0.1", "1e+300", "inf", "-nan".
std::string shortest_text(double v);
std::string shortest_text(float v);

// A float as a JSON number that prints briefly and holds the same value: the double
// nearest to the float's shortest decimal, so 0.1f is written 0.1 and a reader's
// float(0.1) gives 0.1f back. Non-finite values pass through unchanged.
double shortest(float value);

// [x, y, z], each by shortest().
nlohmann::json vec_json(glm::vec3 v);

// A point in world coordinates, origin + offset: with origin (0, 0, 0) vec_json(offset)
// (the float's shortest decimal), else the double sums (each the shortest decimal that
// reads back to the double).
nlohmann::json point_json(const glm::dvec3& origin, glm::vec3 offset);
// "(x, y, z)" of the same numbers, by shortest_text.
std::string point_text(const glm::dvec3& origin, glm::vec3 offset);

}  // namespace vkpick

#endif  // VKPICK_HOST_BASE_JSON_TEXT_H
