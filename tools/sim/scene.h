#ifndef POINTCULL_TOOLS_SIM_SCENE_H_
#define POINTCULL_TOOLS_SIM_SCENE_H_

// The simulated world: a floor (y = 0, y up, metres) and objects made of a few primitives each,
// modelled on the paper's six: box, coffee can, water heater, paper roll, shoe, toy shuttle.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pointcull::sim {

enum class ObjectClass : std::uint8_t {
  kBox = 1,
  kCoffeeCan = 2,
  kWaterHeater = 3,
  kPaperRoll = 4,
  kShoe = 5,
  kShuttle = 6,
};
inline constexpr int kClassCount = 6;

/// "box", "coffee_can", "water_heater", "paper_roll", "shoe", "shuttle".
const char* ClassName(ObjectClass c);
std::optional<ObjectClass> ParseClass(const std::string& name);
std::vector<ObjectClass> AllClasses();

using Rgb = std::array<float, 3>;  // 0..255

/// One primitive in its object's frame (x right, y up, z forward, origin on the floor).
struct Primitive {
  enum class Kind : std::uint8_t { kBox, kCylinderY, kCylinderX, kEllipsoid } kind = Kind::kBox;
  std::array<float, 3> a{};  // box: min corner; cylinders/ellipsoid: centre
  std::array<float, 3> b{};  // box: max corner; cylinderY: (radius, y0, y1); cylinderX: (radius,
                             // x0, x1); ellipsoid: radii
  Rgb colour{};
  /// Optional band (a label on a can): points with band_lo <= y <= band_hi take band_colour.
  float band_lo = 1, band_hi = 0;
  Rgb band_colour{};
};

struct ObjectModel {
  ObjectClass cls = ObjectClass::kBox;
  std::vector<Primitive> parts;
  /// Bounding sphere in the object frame, for culling rays.
  std::array<float, 3> centre{};
  float radius = 0;
  /// Axis-aligned bounds in the object frame.
  std::array<float, 3> lo{}, hi{};
};

/// Fills a model's bounds (centre, radius, lo, hi) from its parts.
void ComputeBounds(ObjectModel& m);

/// The model of a class, with plausible sizes and colours.
ObjectModel MakeModel(ObjectClass c);

struct Placement {
  float x = 0, z = 0;  ///< on the floor, metres
  float yaw = 0;       ///< radians about +y
};

struct SceneObject {
  std::uint16_t id = 0;  ///< 1.. within a scene; 0 is the floor in label images
  ObjectModel model;
  Placement pose;
};

struct Scene {
  std::vector<SceneObject> objects;
  Rgb floor_colour{120, 115, 105};
  /// Centre of the object layout (what a circling robot looks at).
  float centre_x = 0, centre_z = 0;
};

/// The paper's sets: A = box, coffee can, shoe; B = coffee can, water heater, paper roll, shuttle;
/// C = all six, close together so they occlude each other.
enum class ObjectSet { kA, kB, kC };
std::optional<ObjectSet> ParseSet(const std::string& name);
const char* SetName(ObjectSet s);
Scene MakeSetScene(ObjectSet set);
/// One object alone at the origin (training captures).
Scene MakeSingleObjectScene(ObjectClass c);

}  // namespace pointcull::sim

#endif  // POINTCULL_TOOLS_SIM_SCENE_H_
