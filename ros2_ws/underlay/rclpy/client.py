"""rclpy.client.Client: sends requests and matches replies by (writer handle, sequence)."""
import itertools
import threading
import time

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState
from cyclonedds.internal import InvalidSample

from rlp_underlay import dds
from rclpy.task import Future

# Like rmw_cyclonedds, sequence numbers count from 1 per process.
_sequence = itertools.count(1)
_sequence_lock = threading.Lock()


class Client:

    def __init__(self, node, srv_type, srv_name, qos_profile, callback_group):
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        self._node = node
        self.context = node.context
        self.srv_type = srv_type
        self.srv_name = srv_name
        self.qos_profile = qos_profile
        self.callback_group = callback_group
        request_topic, reply_topic = 'rq' + srv_name + 'Request', 'rr' + srv_name + 'Reply'
        csid = node.context._next_csid()
        user_data = dds.service_user_data('clientid', csid, srv_type._TYPE_HASH)
        qos = dds.endpoint_qos(qos_profile, user_data)
        reader_qos = dds.endpoint_qos(qos_profile, user_data, reader=True)
        participant = node.context._participant
        # The reply reader exists before the request writer, so no reply can be missed.
        self._reader = DataReader(
            participant, node._dds_topic(reply_topic, srv_type._dds_response_type), reader_qos)
        self._writer = DataWriter(
            participant, node._dds_topic(request_topic, srv_type._dds_request_type), qos)
        self._condition = ReadCondition(
            self._reader, SampleState.Any | ViewState.Any | InstanceState.Any)
        self._guid = self._writer.get_instance_handle() & 0xFFFFFFFFFFFFFFFF  # a uint64 on the wire
        self._pending = {}
        self._lock = threading.Lock()
        self._gids = (dds.guid_bytes(self._reader), dds.guid_bytes(self._writer))

    @property
    def service_name(self):
        return self.srv_name

    @property
    def handle(self):
        return self._reader

    def call_async(self, request):
        if not isinstance(request, self.srv_type.Request):
            raise TypeError(f'Expected {self.srv_type.Request.__name__}, got '
                            f'{type(request).__name__}')
        with _sequence_lock:
            seq = next(_sequence)
        future = Future()
        with self._lock:
            self._pending[seq] = future
        future.add_done_callback(lambda f: self._forget(seq, f))
        self._writer.write(self.srv_type._request_to_dds(request, self._guid, seq))
        return future

    def _forget(self, seq, future):
        if future.cancelled():
            with self._lock:
                self._pending.pop(seq, None)

    def call(self, request, timeout_sec=None):
        """Block until the reply arrives; another thread must be spinning the node."""
        done = threading.Event()
        future = self.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(timeout_sec):
            future.cancel()
            return None
        if future.exception() is not None:
            raise future.exception()
        return future.result()

    def remove_pending_request(self, future):
        with self._lock:
            for seq, pending in list(self._pending.items()):
                if pending is future:
                    del self._pending[seq]

    def service_is_ready(self):
        """Both directions matched: a request will be heard and its reply will reach us."""
        return (len(self._writer.get_matched_subscriptions()) > 0
                and len(self._reader.get_matched_publications()) > 0)

    def wait_for_service(self, timeout_sec=None):
        deadline = None if timeout_sec is None else time.monotonic() + timeout_sec
        while self.context.ok() and not self.service_is_ready():
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return self.service_is_ready()

    def _take(self):
        while True:
            samples = self._reader.take(N=1)
            if not samples:
                return None
            sample = samples[0]
            if isinstance(sample, InvalidSample):
                continue
            response, guid, seq = self.srv_type._response_from_dds(sample)
            if guid != self._guid:
                continue  # a reply to another client of the same service
            with self._lock:
                future = self._pending.pop(seq, None)
            if future is not None:
                return response, future

    def _execute(self, taken):
        response, future = taken
        if not future.cancelled():
            future.set_result(response)

    def destroy(self):
        self._node.destroy_client(self)

    def _destroy(self):
        for gid, is_writer in zip(self._gids, (False, True)):
            self._node._graph_dissociate(gid, is_writer)
        dds.delete_entity(self._condition)
        dds.delete_entity(self._reader)
        dds.delete_entity(self._writer)
        self._reader = self._writer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy()
