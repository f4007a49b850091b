// A gRPC server interceptor that counts every RPC's final status by method
// and code (chuted_rpcs_total), for all services of the server (health and
// reflection too), codes that gRPC itself produces included.
#pragma once

#include <grpcpp/support/server_interceptor.h>

#include <memory>

#include "server/metrics.h"

namespace chute::server {

class RpcMetricsFactory : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit RpcMetricsFactory(Metrics& metrics) : metrics_(metrics) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(grpc::experimental::ServerRpcInfo* info) override;

 private:
  Metrics& metrics_;
};

}  // namespace chute::server
