# The Kubernetes manifests (docker/k8s), checked without a cluster: rendered by `kubectl
# kustomize`, loaded into the Python client's API models (python3-kubernetes), every container's
# command checked against the binaries' --help, the probes against the paths and port the real
# server opens (tests/k8s/check_k8s.py). Both come with scripts/setup.sh.
find_program(KUBECTL kubectl)
execute_process(COMMAND /usr/bin/python3 -c "import kubernetes.client, yaml"
                RESULT_VARIABLE SKYLANE_NO_K8S_MODELS OUTPUT_QUIET ERROR_QUIET)
if(KUBECTL AND SKYLANE_NO_K8S_MODELS EQUAL 0)
  add_test(NAME k8s_manifests
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_k8s.py
                   --root ${CMAKE_SOURCE_DIR} --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                   --kubectl ${KUBECTL})
  set_tests_properties(k8s_manifests PROPERTIES TIMEOUT 180)
else()
  message(WARNING "skylane: kubectl or python3-kubernetes missing (bash scripts/setup.sh installs "
                  "them): the k8s_manifests test is not registered")
endif()
