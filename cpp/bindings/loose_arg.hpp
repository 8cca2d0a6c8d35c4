// Loose<Tag>: a keyword argument taken as whatever Python object was passed.
//
// pybind11 converts typed arguments itself, and its TypeError names neither
// the parameter nor what was expected ("incompatible constructor
// arguments"). A Loose argument accepts any object and leaves the
// conversion to the binding (see arg_convert.hpp), which raises a
// ParameterError naming the keyword, the value and the expectation. In
// signatures (help(), __doc__) it shows as Tag::name, the type it should be.
#pragma once

#include <pybind11/pybind11.h>

namespace bbpy {

template <class Tag>
struct Loose {
  pybind11::object object;
};

// What a Loose argument should be, as the signature shows it.
struct AsFloat {
  static constexpr auto name = pybind11::detail::const_name("float");
};
struct AsInt {
  static constexpr auto name = pybind11::detail::const_name("int");
};
struct AsFloats {
  static constexpr auto name = pybind11::detail::const_name("Sequence[float]");
};
struct AsStr {
  static constexpr auto name = pybind11::detail::const_name("str");
};
struct AsSensors {
  static constexpr auto name = pybind11::detail::const_name("dict[str, Sensor] | None");
};
struct AsDisturbances {
  static constexpr auto name = pybind11::detail::const_name("list[Disturbance] | None");
};

}  // namespace bbpy

namespace pybind11::detail {
template <class Tag>
struct type_caster<bbpy::Loose<Tag>> {
  PYBIND11_TYPE_CASTER(bbpy::Loose<Tag>, Tag::name);
  bool load(handle src, bool /*convert*/) {
    value.object = reinterpret_borrow<object>(src);
    return true;
  }
  static handle cast(const bbpy::Loose<Tag>& v, return_value_policy /*policy*/, handle /*parent*/) {
    return v.object.inc_ref();
  }
};
}  // namespace pybind11::detail
