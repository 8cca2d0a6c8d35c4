#pragma once
// Typed pybind11 objects: the same Python tuples, lists and dicts, with their element
// types in the bindings' signatures, and so in the generated stub (tools/gen_stubs.py).
#include <pybind11/pybind11.h>
#include <pybind11/typing.h>

namespace bbpy {
using FloatTuple = pybind11::typing::Tuple<pybind11::float_, pybind11::ellipsis>;
using NameTuple = pybind11::typing::Tuple<pybind11::str, pybind11::ellipsis>;
using FloatDict = pybind11::typing::Dict<pybind11::str, pybind11::float_>;
// A record of mixed values (a run's result, a schema entry): dict[str, typing.Any].
using Record = pybind11::typing::Dict<pybind11::str, pybind11::object>;
}  // namespace bbpy
