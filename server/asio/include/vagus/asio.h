// One event-loop library for the whole project: Boost.Asio, which Boost.Beast (HTTP and
// WebSocket) is built on. Code names it `asio::`, as the standalone library did.
#pragma once

// Boost 1.74's awaitable.hpp uses std::exchange without including <utility> (fixed upstream
// later); C++20 mode exposes it.
#include <utility>

#include <boost/asio.hpp>

namespace asio = boost::asio;
