#include "server/rpc_metrics.h"

#include <string>

namespace chute::server {

namespace {

class RpcMetricsInterceptor : public grpc::experimental::Interceptor {
 public:
  RpcMetricsInterceptor(Metrics& metrics, const char* method) : metrics_(metrics), method_(method ? method : "") {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    // The status is final when it is about to be sent.
    if (methods->QueryInterceptionHookPoint(grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS))
      metrics_.count_rpc(method_, status_code_name(methods->GetSendStatus().error_code()));
    methods->Proceed();
  }

 private:
  Metrics& metrics_;
  std::string method_;
};

}  // namespace

grpc::experimental::Interceptor* RpcMetricsFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  return new RpcMetricsInterceptor(metrics_, info->method());
}

}  // namespace chute::server
