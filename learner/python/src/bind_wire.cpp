// The generated allocation-free wire checks (lcmtypes/gen_wire_checks.py),
// so that Python receivers check every byte string against the type's layout
// and maxima before LCM's generated Python decoder sees it, like C and C++.
#include "common.hpp"

#include <memory>

extern "C" {
#include "memtirl/bus_local.h"
#include "memtirl/wire_check.h"
}

namespace memtirl::python {

void bind_wire(py::module_ &m)
{
    m.def("wire_check",
          [](const std::string &type_name, py::bytes data) -> py::tuple {
              const memtirl_wire_type_t *t = memtirl_wire_type_by_name(type_name.c_str());
              if (!t)
                  throw py::value_error("unknown message type '" + type_name + "'");
              std::string_view buf = data;
              memtirl_wire_error_t err{};
              memtirl_wire_reason_t r = t->check(reinterpret_cast<const uint8_t *>(buf.data()), buf.size(), &err);
              if (r == MEMTIRL_WIRE_OK)
                  return py::make_tuple("ok", "");
              return py::make_tuple(memtirl_wire_reason_name(r), std::string(err.message));
          },
          py::arg("type_name"), py::arg("data"),
          "Checks an LCM encoding (trailer already stripped) against type `type_name` (\"learner_status_t\"\n"
          "or \"memtirl.learner_status_t\"): returns (\"ok\", \"\") or (reason, message naming field and byte).");
    m.def("bus_url_check",
          [](const std::string &url, bool multi_host) {
              char err[256] = "";
              if (memtirl_bus_url_check(url.c_str(), multi_host ? 1 : 0, err, sizeof err) != 0)
                  throw py::value_error(err);
          },
          py::arg("url"), py::arg("multi_host") = false,
          "Raises ValueError for a udpm URL whose ttl is above 0 (unless multi_host) or not a number.");
    py::class_<memtirl_bus_local_t>(m, "BusLocalFilter", "The local-only socket filter of docs/security.md.")
        .def_readonly("num_sockets", &memtirl_bus_local_t::nfds)
        .def_property_readonly("dropped", [](const memtirl_bus_local_t &l) { return memtirl_bus_local_dropped(&l); },
                               "datagrams dropped since the filter was attached (also buffer overflows)");
    m.def("bus_local_only",
          [](const std::string &url) {
              memtirl_bus_local_t l{};
              char err[256] = "";
              if (memtirl_bus_local_only(url.c_str(), &l, err, sizeof err) != 0)
                  throw py::value_error(err);
              return l;
          },
          py::arg("url"),
          "Attaches the kernel filter that drops datagrams from other hosts to this process's LCM\n"
          "receive socket(s) of `url` (call after the first subscribe).");
    m.def("wire_type_names", [] {
        std::vector<std::string> names;
        for (size_t i = 0; i < memtirl_wire_num_types; ++i)
            names.emplace_back(memtirl_wire_types[i].name);
        return names;
    }, "Every message type the wire checks know.");
}

} // namespace memtirl::python
