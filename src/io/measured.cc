// TEMPORARY (replaced by the reader from the data branch)
#include "io/measured.h"
#include "io/input_error.h"
namespace haulsim::io {
const MeasuredChannel* MeasuredTest::Find(Quantity q, int vehicle) const {
  for (const MeasuredChannel& c : channels)
    if (c.quantity == q && (vehicle < 0 || c.vehicle == vehicle)) return &c;
  return nullptr;
}
const char* QuantityName(Quantity q) {
  switch (q) {
    case Quantity::kCouplerForce: return "coupler_force";
    case Quantity::kDeflection: return "deflection";
    case Quantity::kSpeed: return "speed";
    case Quantity::kPressure: return "pressure";
  }
  return "?";
}
MeasuredTest ReadMeasuredTest(const std::string& p) { throw InputError(p + ": reader pending"); }
std::vector<MeasuredTest> ReadCampaign(const std::string& p) { throw InputError(p + ": reader pending"); }
}
