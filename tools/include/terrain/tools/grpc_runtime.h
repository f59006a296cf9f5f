// GrpcRuntime: gRPC's library held for the whole of a command's main. Without it gRPC tears its
// globals down during static destruction, while its own threads may still be finishing work of
// calls that ended (tf-load died there with SIGSEGV, after a run whose streams reconnected, its
// report already written). Declared first in main, it is destroyed last and shuts gRPC down
// there, waiting for those threads (grpc_shutdown_blocking), before any static goes.
#pragma once

#include <grpc/grpc.h>

namespace terrain::tools {

class GrpcRuntime {
  public:
    GrpcRuntime() { grpc_init(); }
    ~GrpcRuntime() { grpc_shutdown_blocking(); }
    GrpcRuntime(const GrpcRuntime&) = delete;
    GrpcRuntime& operator=(const GrpcRuntime&) = delete;
};

}  // namespace terrain::tools
