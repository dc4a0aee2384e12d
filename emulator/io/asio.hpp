// The one way to include Boost.Asio in lss-emu. Boost 1.74's Asio in C++20 mode
// with g++ 12 uses std::exchange without including <utility> (awaitable.hpp), so
// <utility> must come first. Every Asio user includes this header, never Asio directly.
#pragma once

#include <utility>

#include <boost/asio.hpp>

namespace lss::io {
namespace asio = boost::asio;
}  // namespace lss::io
