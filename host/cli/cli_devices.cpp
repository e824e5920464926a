// `vkpick devices`: the Vulkan physical devices, the limits that matter, and the choice.
#include <iostream>

#include "cast/engine_client.h"
#include "cli/cli_commands.h"
#include "cli/cli_common.h"

namespace vkpick::cli {

namespace {

std::string version_string(uint32_t v) {
  return std::to_string(v >> 22) + "." + std::to_string((v >> 12) & 0x3ff) + "." +
         std::to_string(v & 0xfff);
}

void run_devices(const std::string& device, bool json) {
  const auto devices = enumerate_devices(device_choice_from(device));
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (size_t i = 0; i < devices.size(); ++i) {
      const auto& d = devices[i];
      out.push_back({{"index", i},
                     {"name", d.name},
                     {"type", device_type_name(d.device_type)},
                     {"api_version", version_string(d.api_version)},
                     {"driver", d.driver_name},
                     {"driver_info", d.driver_info},
                     {"max_storage_buffer_range", d.max_storage_buffer_range},
                     {"max_memory_allocation_size", d.max_memory_allocation_size},
                     {"device_local_heap_bytes", d.device_local_heap_bytes},
                     {"max_compute_workgroup_invocations", d.max_compute_workgroup_invocations},
                     {"suitable", d.suitable != 0},
                     {"reject_reason", d.reject_reason},
                     {"chosen", d.chosen != 0}});
    }
    std::cout << out.dump(2) << "\n";
    return;
  }
  if (devices.empty()) std::cout << "no Vulkan physical devices\n";
  for (size_t i = 0; i < devices.size(); ++i) {
    const auto& d = devices[i];
    std::cout << (d.chosen ? "* " : "  ") << i << ": " << d.name << " ("
              << device_type_name(d.device_type) << ", Vulkan " << version_string(d.api_version)
              << ", " << d.driver_name << " " << d.driver_info << ")\n"
              << "     maxStorageBufferRange " << d.max_storage_buffer_range
              << ", maxMemoryAllocationSize " << d.max_memory_allocation_size
              << ", device-local heap " << (d.device_local_heap_bytes >> 20) << " MiB"
              << ", maxComputeWorkGroupInvocations " << d.max_compute_workgroup_invocations << "\n";
    if (!d.suitable) std::cout << "     not usable: " << d.reject_reason << "\n";
  }
  std::cout << "(* = the device vkpick uses; override with --device INDEX|NAME or VKPICK_DEVICE)\n";
}

}  // namespace

void add_devices_command(CLI::App& app, int& exit_code) {
  auto device = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("devices", "List Vulkan devices and the one vkpick uses");
  add_device_option(*cmd, *device);
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->callback([device, json, &exit_code] {
    exit_code = run_command([&] { run_devices(*device, *json); });
  });
}

}  // namespace vkpick::cli
