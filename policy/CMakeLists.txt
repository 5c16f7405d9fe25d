# firl_policy: policy weights (spec, checksum, messages), safetensors files and the Eigen
# Q-network the agents run. No libtorch.
add_library(firl_policy
  policy_weights.cpp
  safetensors.cpp
  qnet_eigen.cpp
)
target_link_libraries(firl_policy
  PUBLIC firl_protocol
  PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json
)
