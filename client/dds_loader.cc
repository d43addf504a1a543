// makeDdsTransport (client/transport.h): loads the DDS transport plugin on the
// first "dds://" client, so that librtfgo_client.so itself needs no Cyclone DDS
// (nor iceoryx) and an HTTP-only program never maps it. The plugin is looked
// for in rtfgo/ beside this library (the build tree and every install prefix
// share that layout), then by name (LD_LIBRARY_PATH, the system directories).
// It is never unloaded: transports and their reader threads live in it, and
// dlclose() under a running thread is undefined.
#include <dlfcn.h>

#include <string>

#include "client/transport.h"

namespace rtfgo::client_internal {
namespace {

// The directory holding this library (as the dynamic loader found it).
std::string ownDirectory() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&ownDirectory), &info) == 0 || info.dli_fname == nullptr) return "";
  const std::string path = info.dli_fname;
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

Result<DdsPluginEntry> loadPlugin() {
  const std::string beside = ownDirectory() + "/rtfgo/" + kDdsPluginFile;
  void* handle = dlopen(beside.c_str(), RTLD_NOW | RTLD_LOCAL);
  std::string why;
  if (handle == nullptr) {
    why = dlerror();
    handle = dlopen(kDdsPluginFile, RTLD_NOW | RTLD_LOCAL);
  }
  if (handle == nullptr) {
    return Status(StatusCode::kFailedPrecondition, std::string("client: the DDS transport is not installed (") +
                                                       kDdsPluginFile +
                                                       ", Debian package librtfgo-client-dds): " + why);
  }
  void* entry = dlsym(handle, kDdsPluginEntry);
  if (entry == nullptr) {
    return Status(StatusCode::kFailedPrecondition,
                  std::string("client: ") + kDdsPluginFile + " has no " + kDdsPluginEntry + " (another version?)");
  }
  return reinterpret_cast<DdsPluginEntry>(entry);
}

}  // namespace

Result<std::unique_ptr<Transport>> makeDdsTransport(int domain, const ClientOptions& options,
                                                    std::unique_ptr<Transport> http) {
  Result<DdsPluginEntry> entry = loadPlugin();
  if (!entry.ok()) return entry.status();
  Status error(StatusCode::kInternal, "client: the DDS plugin failed without a reason");
  Transport* t = entry.value()(domain, &options, http.release(), &error);
  if (t == nullptr) return error;
  return std::unique_ptr<Transport>(t);
}

}  // namespace rtfgo::client_internal
