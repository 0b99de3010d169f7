"""Benchmarks: `python -m act_iace.bench {data,model,train,sim,eval,gpu,capacity}`."""
