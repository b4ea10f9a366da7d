#include "sim/scene.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pointcull::sim {
namespace {

Primitive Box(std::array<float, 3> lo, std::array<float, 3> hi, Rgb c) {
  Primitive p;
  p.kind = Primitive::Kind::kBox;
  p.a = lo;
  p.b = hi;
  p.colour = c;
  return p;
}

Primitive CylY(float cx, float cz, float r, float y0, float y1, Rgb c) {
  Primitive p;
  p.kind = Primitive::Kind::kCylinderY;
  p.a = {cx, 0, cz};
  p.b = {r, y0, y1};
  p.colour = c;
  return p;
}

Primitive CylX(float cy, float cz, float r, float x0, float x1, Rgb c) {
  Primitive p;
  p.kind = Primitive::Kind::kCylinderX;
  p.a = {0, cy, cz};
  p.b = {r, x0, x1};
  p.colour = c;
  return p;
}

Primitive Ellipsoid(std::array<float, 3> centre, std::array<float, 3> radii, Rgb c) {
  Primitive p;
  p.kind = Primitive::Kind::kEllipsoid;
  p.a = centre;
  p.b = radii;
  p.colour = c;
  return p;
}

void Bounds(const Primitive& p, std::array<float, 3>& lo, std::array<float, 3>& hi) {
  switch (p.kind) {
    case Primitive::Kind::kBox:
      lo = p.a;
      hi = p.b;
      return;
    case Primitive::Kind::kCylinderY:
      lo = {p.a[0] - p.b[0], p.b[1], p.a[2] - p.b[0]};
      hi = {p.a[0] + p.b[0], p.b[2], p.a[2] + p.b[0]};
      return;
    case Primitive::Kind::kCylinderX:
      lo = {p.b[1], p.a[1] - p.b[0], p.a[2] - p.b[0]};
      hi = {p.b[2], p.a[1] + p.b[0], p.a[2] + p.b[0]};
      return;
    case Primitive::Kind::kEllipsoid:
      for (int i = 0; i < 3; ++i) {
        lo[static_cast<std::size_t>(i)] = p.a[static_cast<std::size_t>(i)] - p.b[static_cast<std::size_t>(i)];
        hi[static_cast<std::size_t>(i)] = p.a[static_cast<std::size_t>(i)] + p.b[static_cast<std::size_t>(i)];
      }
      return;
  }
}

}  // namespace

void ComputeBounds(ObjectModel& m) {
  m.lo = {1e9F, 1e9F, 1e9F};
  m.hi = {-1e9F, -1e9F, -1e9F};
  for (const Primitive& p : m.parts) {
    std::array<float, 3> lo{}, hi{};
    Bounds(p, lo, hi);
    for (std::size_t i = 0; i < 3; ++i) {
      m.lo[i] = std::min(m.lo[i], lo[i]);
      m.hi[i] = std::max(m.hi[i], hi[i]);
    }
  }
  float r2 = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    m.centre[i] = 0.5F * (m.lo[i] + m.hi[i]);
    const float h = 0.5F * (m.hi[i] - m.lo[i]);
    r2 += h * h;
  }
  m.radius = std::sqrt(r2);
}


const char* ClassName(ObjectClass c) {
  switch (c) {
    case ObjectClass::kBox: return "box";
    case ObjectClass::kCoffeeCan: return "coffee_can";
    case ObjectClass::kWaterHeater: return "water_heater";
    case ObjectClass::kPaperRoll: return "paper_roll";
    case ObjectClass::kShoe: return "shoe";
    case ObjectClass::kShuttle: return "shuttle";
  }
  return "unknown";
}

std::vector<ObjectClass> AllClasses() {
  return {ObjectClass::kBox,       ObjectClass::kCoffeeCan, ObjectClass::kWaterHeater,
          ObjectClass::kPaperRoll, ObjectClass::kShoe,      ObjectClass::kShuttle};
}

std::optional<ObjectClass> ParseClass(const std::string& name) {
  for (ObjectClass c : AllClasses()) {
    if (name == ClassName(c)) return c;
  }
  return std::nullopt;
}

ObjectModel MakeModel(ObjectClass c) {
  ObjectModel m;
  m.cls = c;
  switch (c) {
    case ObjectClass::kBox:  // a cardboard box with a strip of tape over the top
      m.parts.push_back(Box({-0.15F, 0, -0.10F}, {0.15F, 0.25F, 0.10F}, {165, 125, 80}));
      m.parts.push_back(Box({-0.15F, 0.25F, -0.025F}, {0.15F, 0.253F, 0.025F}, {200, 190, 160}));
      break;
    case ObjectClass::kCoffeeCan: {  // 10 cm tin, red with a dark label band
      Primitive can = CylY(0, 0, 0.05F, 0, 0.14F, {170, 40, 35});
      can.band_lo = 0.04F;
      can.band_hi = 0.10F;
      can.band_colour = {60, 35, 25};
      m.parts.push_back(can);
      m.parts.push_back(CylY(0, 0, 0.048F, 0.14F, 0.145F, {185, 185, 190}));  // lid
      break;
    }
    case ObjectClass::kWaterHeater: {  // a small white tank with a domed top and a blue band
      Primitive tank = CylY(0, 0, 0.17F, 0.03F, 0.50F, {225, 225, 220});
      tank.band_lo = 0.40F;
      tank.band_hi = 0.43F;
      tank.band_colour = {40, 80, 170};
      m.parts.push_back(tank);
      m.parts.push_back(Ellipsoid({0, 0.50F, 0}, {0.17F, 0.06F, 0.17F}, {225, 225, 220}));
      m.parts.push_back(CylY(0, 0, 0.15F, 0, 0.03F, {90, 90, 95}));  // base ring
      break;
    }
    case ObjectClass::kPaperRoll: {  // kitchen roll on end, white with a brown core on top
      m.parts.push_back(CylY(0, 0, 0.06F, 0, 0.24F, {238, 236, 228}));
      m.parts.push_back(CylY(0, 0, 0.021F, 0.24F, 0.242F, {150, 110, 70}));
      break;
    }
    case ObjectClass::kShoe:  // dark blue upper on a white sole, toe along +x
      m.parts.push_back(Box({-0.14F, 0, -0.05F}, {0.14F, 0.025F, 0.05F}, {230, 230, 225}));
      m.parts.push_back(Ellipsoid({0.02F, 0.045F, 0}, {0.12F, 0.045F, 0.045F}, {35, 45, 90}));
      m.parts.push_back(Box({-0.14F, 0.02F, -0.04F}, {-0.06F, 0.11F, 0.04F}, {35, 45, 90}));
      break;
    case ObjectClass::kShuttle:  // white fuselage on its gear, black nose, wings and a tail fin
      m.parts.push_back(CylX(0.08F, 0, 0.04F, -0.15F, 0.12F, {235, 235, 235}));
      m.parts.push_back(Ellipsoid({0.12F, 0.08F, 0}, {0.06F, 0.04F, 0.04F}, {30, 30, 30}));
      m.parts.push_back(Box({-0.13F, 0.055F, -0.12F}, {0.03F, 0.065F, 0.12F}, {210, 210, 215}));
      m.parts.push_back(Box({-0.15F, 0.09F, -0.005F}, {-0.08F, 0.19F, 0.005F}, {210, 210, 215}));
      m.parts.push_back(Box({-0.02F, 0, -0.01F}, {0.02F, 0.045F, 0.01F}, {60, 60, 60}));  // gear
      break;
  }
  ComputeBounds(m);
  return m;
}

std::optional<ObjectSet> ParseSet(const std::string& name) {
  if (name == "A" || name == "a") return ObjectSet::kA;
  if (name == "B" || name == "b") return ObjectSet::kB;
  if (name == "C" || name == "c") return ObjectSet::kC;
  return std::nullopt;
}

const char* SetName(ObjectSet s) {
  switch (s) {
    case ObjectSet::kA: return "A";
    case ObjectSet::kB: return "B";
    case ObjectSet::kC: return "C";
  }
  return "?";
}

Scene MakeSetScene(ObjectSet set) {
  struct Item {
    ObjectClass cls;
    Placement pose;
  };
  std::vector<Item> items;
  switch (set) {
    case ObjectSet::kA:
      items = {{ObjectClass::kBox, {-0.35F, 0.10F, 0.3F}},
               {ObjectClass::kCoffeeCan, {0.30F, 0.25F, 0}},
               {ObjectClass::kShoe, {0.10F, -0.35F, 1.1F}}};
      break;
    case ObjectSet::kB:
      items = {{ObjectClass::kCoffeeCan, {0.35F, 0.30F, 0}},
               {ObjectClass::kWaterHeater, {-0.30F, 0.20F, 0}},
               {ObjectClass::kPaperRoll, {0.35F, -0.30F, 0}},
               {ObjectClass::kShuttle, {-0.25F, -0.40F, 2.2F}}};
      break;
    case ObjectSet::kC:  // tight: every view has something in front of something else
      items = {{ObjectClass::kBox, {-0.22F, 0.05F, 0.5F}},
               {ObjectClass::kCoffeeCan, {0.05F, 0.22F, 0}},
               {ObjectClass::kWaterHeater, {0.25F, -0.10F, 0}},
               {ObjectClass::kPaperRoll, {-0.05F, -0.25F, 0}},
               {ObjectClass::kShoe, {0.20F, 0.28F, 2.4F}},
               {ObjectClass::kShuttle, {-0.30F, -0.28F, 0.8F}}};
      break;
  }
  Scene scene;
  std::uint16_t id = 1;
  for (const Item& item : items) scene.objects.push_back(SceneObject{id++, MakeModel(item.cls), item.pose});
  return scene;
}

Scene MakeSingleObjectScene(ObjectClass c) {
  Scene scene;
  scene.objects.push_back(SceneObject{1, MakeModel(c), Placement{}});
  return scene;
}

}  // namespace pointcull::sim
