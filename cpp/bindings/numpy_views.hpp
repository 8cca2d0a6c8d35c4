// numpy arrays over engine-owned buffers, made once per run.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>

#include "bb/block_api/span.hpp"

namespace bbpy {

namespace py = pybind11;

// A 1-D float64 array viewing `span`; `owner` keeps the memory alive as long
// as the array lives. Read-only unless `writeable`.
py::array_t<double> view_of(bb::Span<const double> span, const std::shared_ptr<void>& owner, bool writeable);

}  // namespace bbpy
